"""From results rows to tables: one flat row per run, then one summary row per group of seeds.

A group is every run that differs only in its seed: same learner, env, variant, budget and learner
options. Its metrics are summarised by their mean and a bootstrap confidence interval of the mean
over the seeds (percentile bootstrap, drawn from a seeded generator, so reports are reproducible).
"""

from __future__ import annotations

import csv
import io
import json
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

METRICS = ("speed", "speed_ratio", "greedy_return", "return_ratio", "fall_rate")
"""The metrics of the summary table unless told otherwise."""
NOT_AVAILABLE = (
    "n/a: no value in any seed of the group. The optima, and the ratios to them, exist only for "
    "hexapod variants small enough for the exact solver (`hexapod optimal --env ENV -o ...` says "
    "why a variant is not), and a ratio only where its optimum is positive."
)
"""The note under a summary table that shows n/a."""

BOOTSTRAP_SAMPLES = 2000


def _text(value: Any) -> str:
    return value if isinstance(value, str) else json.dumps(value, sort_keys=True)


def variant_label(options: dict[str, Any]) -> str:
    """Return ``"p_fail=0.1, zones=4"`` (``"default"`` for no options)."""
    return ", ".join(f"{k}={_text(v)}" for k, v in sorted(options.items())) or "default"


@dataclass(frozen=True)
class Run:
    """One results row, flattened."""

    group: tuple[str, str, str, str, str]  # algo, env, variant, budget, learner options
    seed: int
    metrics: dict[str, float | None]
    curve: dict[str, Any]
    row: dict[str, Any]

    @property
    def algo(self) -> str:
        return self.group[0]

    @property
    def variant(self) -> tuple[str, str]:
        """(env, variant label)."""
        return self.group[1], self.group[2]


def runs_of(rows: Sequence[dict[str, Any]]) -> list[Run]:
    runs = []
    for row in rows:
        spec = row["spec"]
        group = (
            spec["algo"],
            spec["env"],
            variant_label(spec["env_options"]),
            variant_label(spec["budget"]),
            variant_label(spec["learner_options"]),
        )
        runs.append(Run(group, spec["seed"], row["metrics"], row["curve"], row))
    return runs


def groups_of(runs: Sequence[Run]) -> dict[tuple, list[Run]]:
    """Runs by group, groups sorted, runs by seed."""
    groups: dict[tuple, list[Run]] = {}
    for run in runs:
        groups.setdefault(run.group, []).append(run)
    return {g: sorted(groups[g], key=lambda r: r.seed) for g in sorted(groups)}


def mean_interval(
    values: np.ndarray, rng: np.random.Generator, confidence: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Mean and bootstrap interval over axis 0 of ``values [n, ...]``."""
    n = values.shape[0]
    means = values[rng.integers(0, n, size=(BOOTSTRAP_SAMPLES, n))].mean(axis=1)
    tail = 100 * (1 - confidence) / 2
    low, high = np.percentile(means, [tail, 100 - tail], axis=0)
    return values.mean(axis=0), low, high


def summarise(
    runs: Sequence[Run], metrics: Sequence[str], seed: int, confidence: float = 0.95
) -> list[dict[str, Any]]:
    """Return one summary row per group: the group's parameters, ``n`` (its runs) and per metric
    ``mean``, ``low``, ``high`` and ``n``, the runs that have a value of it (a run whose metric is
    missing or null is counted out of that metric's mean, never silently: the markdown says "k of n
    seeds"); None when no run of the group has the metric."""
    rng = np.random.default_rng(seed)
    table = []
    for group, members in groups_of(runs).items():
        row: dict[str, Any] = dict(
            zip(("algo", "env", "variant", "budget", "learner_options"), group, strict=True)
        )
        row["n"] = len(members)
        for metric in metrics:
            values = np.array(
                [m.metrics.get(metric) for m in members if m.metrics.get(metric) is not None],
                dtype=np.float64,
            )
            if values.size:
                mean, low, high = mean_interval(values, rng, confidence)
                row[metric] = {
                    "mean": float(mean),
                    "low": float(low),
                    "high": float(high),
                    "n": int(values.size),
                }
            else:
                row[metric] = None
        table.append(row)
    return table


SUMMARY_PARTS = ("mean", "low", "high", "n")
"""A metric's columns in the summary CSV (``n``: the seeds that have a value of it)."""
PARAMETERS = ("algo", "env", "variant", "budget", "learner_options", "n")


def summary_csv(table: Sequence[dict[str, Any]], metrics: Sequence[str]) -> str:
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow([*PARAMETERS, *(f"{m}_{part}" for m in metrics for part in SUMMARY_PARTS)])
    for row in table:
        cells = [row[p] for p in PARAMETERS]
        for metric in metrics:
            summary = row[metric] or dict.fromkeys(SUMMARY_PARTS, "")
            cells += [summary[part] for part in SUMMARY_PARTS]
        writer.writerow(cells)
    return out.getvalue()


def summary_markdown(
    table: Sequence[dict[str, Any]], metrics: Sequence[str], confidence: float = 0.95
) -> str:
    header = ["learner", "env", "variant", "budget", "seeds", *metrics]
    lines = [
        f"Mean over seeds [{100 * confidence:g}% bootstrap interval of the mean].",
        "",
        "| " + " | ".join(header) + " |",
        "|" + "---|" * len(header),
    ]
    for row in table:
        algo = row["algo"] + (
            f" ({row['learner_options']})" if row["learner_options"] != "default" else ""
        )
        cells = [algo, row["env"], row["variant"], row["budget"], str(row["n"])]
        cells += [_cell(row[metric], row["n"]) for metric in metrics]
        lines.append("| " + " | ".join(cells) + " |")
    if any(row[metric] is None for row in table for metric in metrics):
        lines += ["", NOT_AVAILABLE]
    return "\n".join(lines) + "\n"


def failures_markdown(failures: Sequence[dict[str, Any]]) -> str:
    """Return the runs recorded as failed (failure rows), a line each with its error ("" for
    none)."""
    if not failures:
        return ""
    lines = ["", "## Failed runs", "", f"{len(failures)} run(s) raised and have no results:", ""]
    for row in failures:
        spec = row["spec"]
        run = f"{spec['algo']} on {spec['env']} ({variant_label(spec['env_options'])})"
        options = variant_label(spec["learner_options"])
        lines.append(f"- {run}, learner options {options}, seed {spec['seed']}: {row['failed']}")
    return "\n".join(lines) + "\n"


def _cell(summary: dict[str, Any] | None, runs: int) -> str:
    """A metric's summary in the markdown table: mean [low, high], and of how many of the group's
    ``runs`` seeds when some have no value."""
    if summary is None:
        return "n/a"
    text = f"{summary['mean']:.3g} [{summary['low']:.3g}, {summary['high']:.3g}]"
    return text if summary["n"] == runs else f"{text} ({summary['n']} of {runs} seeds)"


def runs_csv(runs: Sequence[Run]) -> str:
    """Return every run on a line: its key, parameters, seed, every metric and its timing."""
    metrics = sorted({m for run in runs for m in run.metrics})
    timing = sorted({t for run in runs for t in run.row.get("timing", {})})
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(["key", *PARAMETERS[:-1], "seed", *metrics, *timing])
    for run in runs:
        writer.writerow(
            [
                run.row["key"],
                *run.group,
                run.seed,
                *("" if run.metrics.get(m) is None else run.metrics[m] for m in metrics),
                *(run.row["timing"].get(t, "") for t in timing),
            ]
        )
    return out.getvalue()


def mean_curve(
    members: Sequence[Run], rng: np.random.Generator, confidence: float = 0.95
) -> dict[str, Any] | None:
    """Return the group's learning curve: mean and interval over its seeds, on the x of the shortest
    curve (the others interpolated onto it). None when the runs recorded none."""
    curves = [m.curve for m in members if m.curve.get("x")]
    if not curves:
        return None
    x = np.asarray(min(curves, key=lambda c: c["x"][-1])["x"], dtype=np.float64)
    ys = np.stack([np.interp(x, c["x"], c["y"]) for c in curves])
    mean, low, high = mean_interval(ys, rng, confidence)
    first = curves[0]
    return {
        "x": x,
        "mean": mean,
        "low": low,
        "high": high,
        "x_label": first["x_label"],
        "y_label": first["y_label"],
        "n": len(curves),
    }
