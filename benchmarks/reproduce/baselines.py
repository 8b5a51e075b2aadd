"""The paper's Kafka experiment for every learner that learns per step, over many seeds.

Each learner of :data:`agents.registry.LEARNERS` whose ``learn`` takes a budget of steps (the
tabular Q-learners and the DQN baselines; not the GA, which scores whole controllers) gets the
experiment of Figure 5: the Kafka robot, 10-step episodes from BCBCBC, the paper's linear
``p_explore`` from 1 to 0 over the run, 3000 steps. Each run is a sweep run
(:func:`benchmarks.sweep.runner.run`), so its metrics are the sweep's: ``return_ratio`` (the greedy
controller's 10-step return from BCBCBC over the DP optimum, 60 clicks) and ``speed`` (its clicks
per step over a long rollout). The DQNs are slow, so they get fewer seeds (and, in a quick run,
fewer steps). Random lookup tables, one per seed, give the floor.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from agents.dqn import DQNBaseline
from agents.registry import LEARNERS
from benchmarks.kafka_seeds import random_controller
from benchmarks.reproduce.budgets import KAFKA_STEPS, Budget
from benchmarks.reproduce.files import write_csv, write_text
from benchmarks.reproduce.kafka_run import LEARNER_OPTIONS, kafka_spec
from benchmarks.reproduce.markdown import table
from benchmarks.sweep import runner
from benchmarks.sweep.aggregate import mean_interval
from benchmarks.sweep.executors import LocalExecutor
from benchmarks.sweep.grid import RunSpec
from benchmarks.sweep.plugins import budget_keywords

FILES = {"table_md": "baselines.md", "table_csv": "baselines.csv", "runs_csv": "baselines_runs.csv"}
DQN_OPTIONS = {"n_envs": 1, "exploration_fraction": 1.0, "exploration_final_eps": 0.0}
"""One robot, as the paper's, and its linear p_explore from 1 to 0 over the run; the DQNs' other
hyperparameters are their defaults."""
RANDOM = "random tables"
OPTIMUM = "DP optimum"
METRICS = ("return_ratio", "speed", "fall_rate")
CONFIDENCE = 0.95


def learners() -> list[str]:
    """The registered learners that learn per step, in registry order."""
    return [name for name, cls in LEARNERS.items() if "steps" in budget_keywords(cls)]


def is_slow(name: str) -> bool:
    return issubclass(LEARNERS[name], DQNBaseline)


def specs(budget: Budget, seed: int, seeds: int) -> list[RunSpec]:
    """Every run: ``seeds`` seeds from ``seed`` per learner (fewer for the slow ones)."""
    runs = []
    for name in learners():
        slow = is_slow(name)
        options = DQN_OPTIONS if slow else LEARNER_OPTIONS
        steps = budget.slow_steps if slow else KAFKA_STEPS
        n = min(seeds, budget.slow_seeds) if slow else seeds
        runs += [
            kafka_spec(name, options, s, steps, budget.eval_steps) for s in range(seed, seed + n)
        ]
    return runs


def execute(runs: Sequence[RunSpec], workers: int, done: Callable[[], None]) -> list[dict]:
    """Every run's metrics, in the order of ``runs``; ``done()`` after each run completes.

    With several workers the runs go to a process pool, the slow ones first (so that they do not
    end up last on one core); the results do not depend on where a run ran.
    """
    order = sorted(range(len(runs)), key=lambda i: not is_slow(runs[i].algo))
    items = [runs[i].to_dict() for i in order]
    outcomes: Iterator[tuple[int, dict]]
    if workers > 1:
        outcomes = LocalExecutor(workers).map_unordered(runner.run, items)
    else:
        outcomes = enumerate(map(runner.run, items))
    metrics: list[dict | None] = [None] * len(runs)
    for index, row in outcomes:
        metrics[order[index]] = row["metrics"]
        done()
    return metrics


def random_tables(seed: int, seeds: int, eval_steps: int) -> list[dict]:
    """The metrics of uniformly random lookup tables (one per leg role), one per seed."""
    rows = []
    for s in range(seed, seed + seeds):
        spec = kafka_spec("cooperative_q", LEARNER_OPTIONS, s, KAFKA_STEPS, eval_steps)
        rows.append(runner.evaluate(spec, random_controller(s), runner.run_seeds(s)[1]))
    return rows


@dataclass(frozen=True)
class Row:
    """One line of the comparison table."""

    learner: str
    seeds: int
    steps: int | None
    summary: dict[str, tuple[float, float, float]]  # metric -> (mean, low, high)
    optimal: int | None  # seeds whose greedy return is the optimum


def summarise(
    runs: Sequence[RunSpec], metrics: Sequence[dict], random: Sequence[dict], seed: int
) -> list[Row]:
    """The DP optimum, random tables, then each learner: mean and bootstrap interval over seeds."""
    rng = np.random.default_rng(seed)
    first = metrics[0]
    optimum = {"return_ratio": 1.0, "speed": first["optimal_gain"], "fall_rate": 0.0}
    rows = [Row(OPTIMUM, 0, None, {m: (v, v, v) for m, v in optimum.items()}, None)]
    groups: dict[str, tuple[int | None, list[dict]]] = {RANDOM: (None, list(random))}
    for spec, values in zip(runs, metrics, strict=True):
        groups.setdefault(spec.algo, (spec.budget["steps"], []))[1].append(values)
    for name, (steps, members) in groups.items():
        summary = {}
        for metric in METRICS:
            values = np.array([m[metric] for m in members], dtype=np.float64)
            mean, low, high = mean_interval(values, rng, CONFIDENCE)
            summary[metric] = (float(mean), float(low), float(high))
        reached = sum(m["return_ratio"] > 1 - 1e-9 for m in members)
        rows.append(Row(name, len(members), steps, summary, reached))
    return rows


def _cell(value: tuple[float, float, float], digits: int) -> str:
    mean, low, high = value
    if low == high:
        return f"{mean:.{digits}f}"
    return f"{mean:.{digits}f} [{low:.{digits}f}, {high:.{digits}f}]"


def markdown(rows: Sequence[Row]) -> str:
    header = [
        "learner",
        "seeds",
        "training steps",
        "greedy 10-step return / optimum",
        "seeds at the optimum",
        "long-run speed (clicks/step)",
        "falls per step",
    ]
    cells = [
        [
            row.learner,
            row.seeds or "-",
            "-" if row.steps is None else row.steps,
            _cell(row.summary["return_ratio"], 3),
            "-" if row.optimal is None else f"{row.optimal}/{row.seeds}",
            _cell(row.summary["speed"], 2),
            _cell(row.summary["fall_rate"], 3),
        ]
        for row in rows
    ]
    return table(header, cells, align="lrrlrll")


def write(
    rows: Sequence[Row], runs: Sequence[RunSpec], metrics: Sequence[dict], out: Path
) -> list[str]:
    note = (
        f"Mean over seeds [{100 * CONFIDENCE:g}% bootstrap interval of the mean]; Kafka, "
        "10-step episodes from BCBCBC, linear p_explore from 1 to 0 over the training steps.\n\n"
    )
    write_text(out / FILES["table_md"], note + markdown(rows))
    header = ["learner", "seeds", "steps", "optimal_seeds"]
    header += [f"{m}_{part}" for m in METRICS for part in ("mean", "low", "high")]
    write_csv(
        out / FILES["table_csv"],
        header,
        [
            [r.learner, r.seeds, r.steps or "", "" if r.optimal is None else r.optimal]
            + [x for m in METRICS for x in r.summary[m]]
            for r in rows
        ],
    )
    columns = ("greedy_return", "return_ratio", "speed", "reward_rate", "fall_rate")
    write_csv(
        out / FILES["runs_csv"],
        ["learner", "seed", "steps", *columns],
        [
            [spec.algo, spec.seed, spec.budget["steps"], *(m[c] for c in columns)]
            for spec, m in zip(runs, metrics, strict=True)
        ],
    )
    return list(FILES.values())


def headline(rows: Sequence[Row]) -> dict:
    return {
        row.learner: {
            "seeds": row.seeds,
            "steps": row.steps,
            "optimal_seeds": row.optimal,
            **{
                metric: dict(zip(("mean", "low", "high"), row.summary[metric], strict=True))
                for metric in METRICS
            },
        }
        for row in rows
    }
