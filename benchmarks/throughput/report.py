"""Every throughput row, as ``hexapod throughput`` prints them (a Markdown table) and writes them
(JSON)."""

from __future__ import annotations

import importlib.util
from dataclasses import asdict
from pathlib import Path

from benchmarks import files
from benchmarks.throughput import kinematic_rows
from benchmarks.throughput.timing import Row


def measure(
    quick: bool = False, seed: int = 0, pettingzoo_benchmark: bool = True, physics: bool = True
) -> list[Row]:
    """Measure every row (the MuJoCo body's too, unless ``physics`` is false).

    Args:
        quick: shorter timings and fewer agreement pairs (rougher figures).
        seed: the seed of the actions and genomes timed.
        pettingzoo_benchmark: run ``pettingzoo.test.performance_benchmark`` (5 s).
        physics: measure the MuJoCo body's rows, both faces' (imports ``mujoco``).

    Returns:
        The rows, kinematic first (then the body's, then, with the ``[marl]`` extra, the batched
        TorchRL env's).
    """
    repeats = 2 if quick else 5
    rows = kinematic_rows.parallel_env_rows(5_000 if quick else 30_000, repeats, seed)
    if pettingzoo_benchmark:
        rows.append(kinematic_rows.performance_benchmark_row())
    steps = 50 if quick else 100  # short timings, many repeats: robust
    rows += kinematic_rows.batch_env_rows(4096, steps, 3 * repeats, seed)
    rows += kinematic_rows.batched_learner_rows(1000, 1 if quick else 3)
    rows.append(kinematic_rows.ga_fitness_row(100, repeats, seed))
    rows += kinematic_rows.memory_rows()
    if physics:
        from benchmarks.throughput import body_rows, continuous_rows

        rows += body_rows.rows(quick, seed)
        rows += continuous_rows.rows(quick, seed)
    if importlib.util.find_spec("torchrl") is not None:  # the [marl] extra
        from benchmarks.throughput import torchrl_rows

        rows += torchrl_rows.rows(quick, seed)
    return rows


def table(rows: list[Row]) -> str:
    """Return the rows as a Markdown table."""
    lines = [
        "| figure | value | floor | ratio | target | pass |",
        "|---|---|---|---|---|---|",
    ]
    for r in rows:
        floor = "" if r.floor is None else f"{r.floor:,.4g}"
        ratio = "" if r.ratio is None else f"{r.ratio:.3f}"
        lines.append(
            f"| {r.figure} | {r.value:,.4g} {r.unit} | {floor} | {ratio} | {r.target} | "
            f"{'pass' if r.passed else 'FAIL'} |"
        )
    return "\n".join(lines)


def write_json(rows: list[Row], path: str | Path) -> None:
    """Write ``rows`` as JSON (``{"rows": [...]}``) to ``path``, atomically (finite numbers only:
    :func:`benchmarks.files.write_json`)."""
    files.write_json(Path(path), {"rows": [asdict(r) for r in rows]})
