"""The learners under noise and damage: the baselines again on variants of Kafka.

Each variant (action failures with ``p_fail`` 0.1, or one leg stuck, for each leg role) gets the
paper's experiment for every tabular learner and the GA with the speed fitness (mirrored legs
sharing tables, as in the baselines; the GA's fitness is exact on the noiseless robot, so under
action failures it is not trained for them), scored exactly against that variant's own DP optimum
(:mod:`benchmarks.reproduce.scoring`): the greedy 10-step return from BCBCBC beside the long-run
speed. The tabular learners learn batched over seeds (:mod:`agents.batched`).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

from agents.registry import TABULAR_LEARNERS
from benchmarks.files import write_text
from benchmarks.reproduce import baselines
from benchmarks.reproduce.jobs import Job
from benchmarks.reproduce.kafka import LEARNER_OPTIONS
from benchmarks.reproduce.markdown import table
from benchmarks.reproduce.training import kafka_spec
from benchmarks.sweep import plots
from benchmarks.sweep.aggregate import runs_of

FILES = {"table": "damage.md", "figure": "damage.png"}
VARIANTS = {
    "p_fail 0.1": {"p_fail": 0.1},
    "front leg stuck": {"faults": {"L1": "stuck"}},
    "centre leg stuck": {"faults": {"L2": "stuck"}},
    "rear leg stuck": {"faults": {"L3": "stuck"}},
}
"""The variants, by name (a stuck leg keeps its zone from BCBCBC: L1 and L3 in B, L2 in C)."""
GA_OPTIONS = {"fitness": "speed", "share": "roles"}


def specs(budget, seed: int) -> list:
    """Return every run of every variant on ``budget`` (its ``steps``, ``long_run_steps``, ``seeds``
    and ``generations``): the tabular learners over ``seeds`` seeds, the GA over a fifth of them (at
    least one) for ``generations``."""
    runs = []
    ga_seeds = max(1, budget.seeds // 5)
    for options in VARIANTS.values():
        for name in TABULAR_LEARNERS:
            runs += [
                kafka_spec(name, LEARNER_OPTIONS, s, budget.steps, budget.long_run_steps, options)
                for s in range(seed, seed + budget.seeds)
            ]
        runs += [
            kafka_spec(
                "ga",
                GA_OPTIONS,
                s,
                None,
                budget.long_run_steps,
                options,
                generations=budget.generations,
            )
            for s in range(seed, seed + ga_seeds)
        ]
    return runs


def jobs(budget, seed: int) -> list[Job]:
    """Return the jobs of :func:`specs`."""
    return baselines.jobs(specs(budget, seed))


def variant_id(name: str) -> str:
    """Return a variant's key in results.json: its name in snake case (``"p_fail_0.1"``)."""
    return name.replace(" ", "_")


def variant_of(row: dict) -> str:
    options = row["spec"]["env_options"]
    return next((name for name, o in VARIANTS.items() if o == options), "no damage")


def summarise(rows: Sequence[dict], seed: int) -> dict[str, list[baselines.Row]]:
    """Per variant (in order), its comparison table (the DP optimum, then each learner)."""
    grouped: dict[str, list[dict]] = {}
    for row in rows:
        grouped.setdefault(variant_of(row), []).append(row)
    return {name: baselines.summarise(members, [], seed) for name, members in grouped.items()}


def optimum_cells(rows: Sequence[dict]) -> dict[str, tuple[float, float]]:
    """Per variant, its DP optimum: ``(best 10-step return, best long-run reward per step)``."""
    out = {}
    for row in rows:
        metrics = row["metrics"]
        out[variant_of(row)] = (metrics["optimal_return"], metrics["optimal_gain"])
    return out


def markdown(tables: dict[str, list[baselines.Row]], optima: dict[str, tuple]) -> str:
    header = ["variant", "learner", "seeds", *baselines.METRIC_HEADERS]
    cells = []
    for variant, rows in tables.items():
        best_return, gain = optima[variant]
        for row in rows:
            learner = row.learner
            if learner == baselines.OPTIMUM:
                learner = f"DP optimum ({best_return:.3g} clicks, {gain:.3g} clicks/step)"
            cells.append(
                [
                    variant,
                    plots.learner_name(learner),
                    row.seeds or "-",
                    *baselines.metric_cells(row),
                ]
            )
    return table(header, cells, align="llrllll")


def write(rows: Sequence[dict], clean: Sequence[dict], seed: int, out: Path) -> dict[str, Any]:
    """Write the table and the figure (``clean``: the tabular baselines, the undamaged robot);
    returns the tables per variant and the table's Markdown."""
    every = [*clean, *rows]
    tables = summarise(every, seed)
    optima = optimum_cells(every)
    note = (
        "Mean over seeds [95% bootstrap interval of the mean]; each variant scored against its "
        "own DP optimum; the GA evolves with the speed fitness (generations in place of steps).\n\n"
    )
    text = markdown(tables, optima) + "\n" + baselines.commands_markdown(rows)
    write_text(out / FILES["table"], note + text)
    figure = plots.final_speeds(runs_of(every), ("return_ratio", "speed"))
    plots.save_png(figure, out / FILES["figure"])
    return {"tables": tables, "optima": optima, "markdown": text, "files": list(FILES.values())}
