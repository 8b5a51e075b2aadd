"""Sensitivity: cooperative Q-learning under what the paper leaves open.

Measures the paper's Kafka experiment for cooperative Q-learning with one factor varied at a time
around the paper's setting (γ, the initial Q, where ``p_explore`` starts, what a fall costs;
:mod:`benchmarks.reproduce.sensitivity`), each setting over many seeds learned in one batch: the
greedy return over that variant's DP optimum and the long-run speed against the paper's "around
6 clicks/step". Writes ``sensitivity.csv`` and ``sensitivity.png``; results: a row per setting.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from benchmarks.reproduce import sensitivity
from benchmarks.reproduce.baselines import cell
from benchmarks.reproduce.experiment import Claim, Context, Section
from benchmarks.reproduce.jobs import Job
from benchmarks.reproduce.kafka import PAPER_SPEED, STEPS
from benchmarks.reproduce.markdown import table

ID = "sensitivity"
TITLE = "Sensitivity: what the paper leaves open"
NEEDS = ()
OPT_IN = False


@dataclass(frozen=True)
class Budget:
    """What the sensitivity study spends."""

    seeds: int
    """Seeds per setting."""
    steps: int
    """Training steps of every run (the paper's 3000 but in smoke tests)."""
    long_run_steps: int
    """Steps over which a controller's long-run speed is measured."""


BUDGETS = {
    "full": Budget(seeds=100, steps=STEPS, long_run_steps=1000),
    "quick": Budget(seeds=20, steps=STEPS, long_run_steps=300),
    "smoke": Budget(seeds=2, steps=200, long_run_steps=50),
}


def jobs(context: Context) -> list[Job]:
    """Return a job per setting."""
    budget = context.budget
    return sensitivity.jobs(context.seed, budget.seeds, budget.steps, budget.long_run_steps)


def finish(results: list, context: Context, finished: dict[str, Section]) -> Section:
    """Return the table and figure; the claim of the best speed any setting reaches."""
    rows = sensitivity.summarise(results, context.seed)
    files = sensitivity.write(rows, context.out)
    near = sensitivity.closest(rows)
    factor = sensitivity.FACTOR_NAMES.get(near["varied"], "the paper's setting")
    level = "" if near["varied"] == "paper" else f" {near[near['varied']]:g}"
    claim = Claim(
        f"cooperative Q-learning's speed, whatever γ, initial Q, p_explore's start and the "
        f"fall cost ({rows[0]['seeds']} seeds each)",
        "(left open)",
        f"at most {near['speed_mean']:.2f} clicks/step ({factor}{level}); "
        f"{near['good_speed_fraction']:.0%} of its seeds at "
        f"{sensitivity.GOOD * PAPER_SPEED:g} or more",
    )
    return Section(ID, TITLE, markdown(rows), rows, files, [claim])


def _setting(row: dict) -> dict:
    return {k: row[k] for k in ("gamma", "initial_value", "p0", "fall_penalty")}


def _interval(row: dict, metric: str) -> tuple[float, float, float]:
    """A row's mean of ``metric`` and its interval: ``(mean, low, high)``."""
    return row[f"{metric}_mean"], row[f"{metric}_low"], row[f"{metric}_high"]


def markdown(rows: Sequence[dict]) -> str:
    """Return the section's body: the design, the table, the figure, the setting closest to the
    paper."""
    paper = rows[0]
    near = sensitivity.closest(rows)
    reproduced = [r for r in rows if r["speed_mean"] >= sensitivity.GOOD * PAPER_SPEED]
    cells = [
        [
            sensitivity.FACTOR_NAMES.get(r["varied"], "the paper's setting"),
            f"{r['gamma']:g}",
            f"{r['initial_value']:g}",
            f"{r['p0']:g}",
            f"{r['fall_penalty']:g}",
            cell(_interval(r, "return_ratio"), 3),
            f"{r['good_return_fraction']:.2f}",
            cell(_interval(r, "speed"), 2),
            f"{r['good_speed_fraction']:.2f}",
            f"{r['optimal_gain']:g}",
        ]
        for r in rows
    ]
    header = [
        "varied",
        "γ",
        "initial Q",
        "p_explore from",
        "fall penalty",
        "greedy return / optimum",
        "seeds ≥ 0.9",
        "long-run speed",
        f"seeds ≥ {sensitivity.GOOD * PAPER_SPEED:g} clicks/step",
        "DP optimum (clicks/step)",
    ]
    which = (
        "the paper's own setting"
        if near is paper
        else f"{sensitivity.label(near['varied'], sensitivity.Setting(**_setting(near)))}"
    )
    if reproduced:
        verdict = (
            f"{len(reproduced)} setting(s) reproduce the paper's claim on average (a mean speed "
            f"of at least {sensitivity.GOOD * PAPER_SPEED:g} clicks/step)."
        )
    else:
        verdict = (
            "**No setting reproduces it**: none brings the mean long-run speed to "
            f"{sensitivity.GOOD * PAPER_SPEED:g} clicks/step (0.9 of the tripod's); the best "
            f"lets {near['good_speed_fraction']:.0%} of its seeds walk that fast."
        )
    return f"""\
Cooperative Q-learning in the Figure 5 experiment, one factor at a time around the paper's
setting as we read it (γ 0.9, Q from 0, p_explore from 1, a fall costing one stroke),
{paper["seeds"]} seeds per setting learned in one batch. The initial Q levels are the bounds of a
discounted return (rewards lie in [-12, 12] clicks: ±120 at γ 0.9). A fall penalty changes the
task, so each setting's return is scored against its own DP optimum; speed is distance walked per
step, as the paper's odometer measures it. (`sensitivity.csv` has every number.)

{table(header, cells, align="lrrrrlrlrr")}
![sensitivity of cooperative Q-learning](sensitivity.png)

The setting closest to the paper's "around 6 clicks/step" is {which}, at {near["speed_mean"]:.2f}
[{near["speed_low"]:.2f}, {near["speed_high"]:.2f}] clicks/step. {verdict}
"""
