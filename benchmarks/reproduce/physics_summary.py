"""The physics experiment's summaries: a line per learner and where it learned, the rankings, and
the comparison table (every controller's scores on the model and on the body)."""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from typing import Any

import numpy as np

from agents.registry import TABULAR_LEARNERS
from benchmarks.reproduce import baselines, scoring
from benchmarks.reproduce.markdown import table
from benchmarks.reproduce.physics import BODY, MODEL, PLACES, SCORED
from benchmarks.sweep import plots
from benchmarks.sweep.aggregate import mean_interval


def learned_on(row: dict) -> str:
    return BODY if plots.env_name(row["spec"]["env"]) == "KafkaPhysics" else MODEL


def summarise(rows: Sequence[dict], seed: int) -> list[dict[str, Any]]:
    """Return a line per learner and where it learned (random tables first, then the learners in
    :data:`TABULAR_LEARNERS` order, on the model before on the body): seeds, and per metric of
    :data:`SCORED` its mean and bootstrap interval over seeds on the model and on the body."""
    rng = np.random.default_rng(seed)
    groups: dict[tuple[str, str], list[dict]] = {}
    order = [baselines.RANDOM, *TABULAR_LEARNERS]
    for row in sorted(rows, key=lambda r: (order.index(r["spec"]["algo"]), learned_on(r) == BODY)):
        where = "-" if row["spec"]["algo"] == baselines.RANDOM else learned_on(row)
        groups.setdefault((row["spec"]["algo"], where), []).append(row)
    lines = []
    for (name, where), members in groups.items():
        line: dict[str, Any] = {"learner": name, "learned_on": where, "seeds": len(members)}
        for scored, key in ((MODEL, "model_metrics"), (BODY, "metrics")):
            values = np.array([[m[key][metric] for metric in SCORED] for m in members])
            mean, low, high = mean_interval(values, rng, baselines.CONFIDENCE)
            line[scored] = {
                metric: {"mean": float(mean[i]), "low": float(low[i]), "high": float(high[i])}
                for i, metric in enumerate(SCORED)
            }
        lines.append(line)
    return lines


RANKINGS = ((MODEL, MODEL), (MODEL, BODY), (BODY, BODY))
"""The rankings compared: (where the tables learned, where they are scored)."""


def rankings(lines: Sequence[dict]) -> list[dict[str, Any]]:
    """Return the learners by mean greedy return, best first, for each of :data:`RANKINGS` that has
    lines: ``{"learned_on", "scored_on", "order"}``; and ``swaps``, the pairs of learners ranked the
    other way round than in the first ranking, each with whether their bootstrap intervals there
    overlap (then the swap is within the noise of the seeds)."""
    out = []
    for where, scored in RANKINGS:
        chosen = {line["learner"]: line for line in lines if line["learned_on"] == where}
        if not chosen:
            continue
        order = sorted(chosen, key=lambda name: -chosen[name][scored]["return_ratio"]["mean"])
        swaps = []
        for above, below in itertools.combinations(out[0]["order"] if out else order, 2):
            if order.index(above) > order.index(below):
                a, b = (chosen[name][scored]["return_ratio"] for name in (above, below))
                overlap = a["low"] <= b["high"] and b["low"] <= a["high"]
                swaps.append({"learners": [below, above], "intervals_overlap": overlap})
        out.append({"learned_on": where, "scored_on": scored, "order": order, "swaps": swaps})
    return out


def _cell(summary: dict[str, float], digits: int) -> str:
    return baselines.cell((summary["mean"], summary["low"], summary["high"]), digits)


def markdown(lines: Sequence[dict], tripod: dict) -> str:
    """Return the comparison table: the DP tripod's policy, then each line of :func:`summarise`."""
    header = [
        "learner",
        "learned on",
        "seeds",
        "greedy 10-step return / optimum: model",
        "body",
        "long-run speed (clicks/step): model",
        "body",
        "falls per step: model",
        "body",
    ]
    reference = ["DP optimum's policy (the tripod)", "-", "-"] + [
        f"{tripod[where][metric] / (tripod['steps'] if metric == 'falls' else 1):.{digits}f}"
        for metric, digits in (("return_ratio", 3), ("speed", 2), ("falls", 3))
        for where in (MODEL, BODY)
    ]
    cells = [reference]
    for line in lines:
        cells.append(
            [
                plots.learner_name(line["learner"]),
                PLACES.get(line["learned_on"], line["learned_on"]),
                line["seeds"],
            ]
            + [
                _cell(line[scored][metric], 3 if metric != "speed" else 2)
                for metric in SCORED
                for scored in (MODEL, BODY)
            ]
        )
    return table(header, cells, align="llrllllll")


def runs_table(rows: Sequence[dict]) -> tuple[list[str], list[list]]:
    """Return every controller on a line: learner, where it learned, seed, its scores on both."""
    header = ["learner", "learned_on", "seed"]
    header += [f"{metric}_{where}" for metric in scoring.METRICS for where in ("model", "body")]
    body_rows = [
        [row["spec"]["algo"], PLACES[learned_on(row)], row["spec"]["seed"]]
        + [row[key][metric] for metric in scoring.METRICS for key in ("model_metrics", "metrics")]
        for row in rows
    ]
    return header, body_rows
