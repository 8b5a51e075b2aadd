"""How the paper's cooperative Q-learning depends on what the paper leaves open.

The paper fixes the experiment (Kafka, 300 episodes of 10 steps from BCBCBC, a linear
``p_explore``) but not the discount ``gamma``, the initial Q values, where ``p_explore`` starts or
what a fall costs. Each is varied alone around the paper's setting as this reproduction reads it
(gamma 0.9, Q starting at 0, ``p_explore`` from 1, a fall costing one stroke of clicks): a
one-factor-at-a-time design, ten settings, each over many seeds learned in one batch
(:func:`agents.batched.learn_seeds`). Per setting: the greedy controller's 10-step return as a
fraction of that variant's DP optimum (mean and bootstrap interval), the fraction of seeds at 0.9
of it or more, and the long-run speed, which is what the paper's "around 6 clicks/step" measures.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from agents.batched import learn_seeds
from benchmarks.files import write_csv
from benchmarks.reproduce import scoring
from benchmarks.reproduce.jobs import Job
from benchmarks.reproduce.kafka import GAMMA, PAPER_SPEED, STEPS, hyperparameters
from benchmarks.sweep import plots
from benchmarks.sweep.aggregate import mean_interval
from benchmarks.sweep.runner import run_seeds
from hexapod_envs import kafka_v0

FILES = {"table": "sensitivity.csv", "figure": "sensitivity.png"}
LEARNER = "cooperative_q"
MAX_CLICKS = 12.0
"""The largest reward of a step on Kafka (every stance foot strokes its whole length)."""
GOOD = 0.9
"""A seed is counted as good at 0.9 of the optimum (return) or of the tripod's speed."""
CONFIDENCE = 0.95


@dataclass(frozen=True)
class Setting:
    """What the paper leaves open, one value each."""

    gamma: float = GAMMA
    initial_value: float = 0.0
    p0: float = 1.0
    fall_penalty: float = 1.0


PAPER = Setting()
"""The paper's setting as this reproduction reads it (the baselines' cooperative Q-learning)."""
PESSIMISTIC = -MAX_CLICKS / (1 - GAMMA)
"""Q below every discounted return (rewards lie in [-12, 12] clicks, gamma 0.9): -120."""
OPTIMISTIC = MAX_CLICKS / (1 - GAMMA)
"""Q above every discounted return: +120."""
FACTORS = {
    "gamma": (0.0, 0.3, 0.5, 0.7, 0.9),
    "initial_value": (PESSIMISTIC, 0.0, OPTIMISTIC),
    "p0": (1.0, 0.5),
    "fall_penalty": (0.0, 0.5, 1.0),
}
"""Each factor's levels; the others stay at the paper's setting."""
FACTOR_NAMES = {
    "gamma": "discount γ",
    "initial_value": "initial Q",
    "p0": "p_explore at the start",
    "fall_penalty": "fall penalty (strokes)",
}


def settings() -> list[tuple[str, Setting]]:
    """Return the design: the paper's setting, then every other level of each factor alone."""
    out = [("paper", PAPER)]
    for factor, levels in FACTORS.items():
        out += [
            (factor, Setting(**{**asdict(PAPER), factor: level}))
            for level in levels
            if level != getattr(PAPER, factor)
        ]
    return out


def score_setting(
    setting: dict, seeds: Sequence[int], steps: int, long_run_steps: int
) -> list[dict]:
    """Return the cooperative Q-learning of the paper's experiment (``steps`` training steps) under
    ``setting`` (a :class:`Setting` as a dict), learned for every run seed; each seed's exact
    scores."""
    setting = Setting(**setting)
    env = kafka_v0.parallel_env(fall_penalty=setting.fall_penalty)
    learners = learn_seeds(
        LEARNER,
        env,
        [run_seeds(s)[0] for s in seeds],
        steps=steps,
        **hyperparameters(setting.p0, setting.gamma, initial_value=setting.initial_value),
    )
    controllers = [learner.greedy_controller() for learner in learners]
    return scoring.score(env.model, controllers, int(env.max_cycles), long_run_steps)


def label(factor: str, setting: Setting) -> str:
    if factor == "paper":
        return "the paper's setting"
    return f"{FACTOR_NAMES[factor]} {getattr(setting, factor):g}"


def jobs(seed: int, seeds: int, steps: int, long_run_steps: int) -> list[Job]:
    seed_list = list(range(seed, seed + seeds))
    return [
        Job(
            label(factor, setting),
            "benchmarks.reproduce.sensitivity:score_setting",
            (asdict(setting), seed_list, steps, long_run_steps),
            (0.4 + 0.001 * seeds) * steps / STEPS,
        )
        for factor, setting in settings()
    ]


def summarise(results: Sequence[list[dict]], seed: int) -> list[dict]:
    """Return a row per setting, in the design's order."""
    rng = np.random.default_rng(seed)
    rows = []
    for (factor, setting), metrics in zip(settings(), results, strict=True):
        ratio = np.array([m["return_ratio"] for m in metrics])
        speed = np.array([m["speed"] for m in metrics])
        r_mean, r_low, r_high = mean_interval(ratio, rng, CONFIDENCE)
        s_mean, s_low, s_high = mean_interval(speed, rng, CONFIDENCE)
        rows.append(
            {
                "varied": factor,
                **asdict(setting),
                "seeds": len(metrics),
                "return_ratio_mean": float(r_mean),
                "return_ratio_low": float(r_low),
                "return_ratio_high": float(r_high),
                "good_return_fraction": float(np.mean(ratio >= GOOD - 1e-9)),
                "speed_mean": float(s_mean),
                "speed_low": float(s_low),
                "speed_high": float(s_high),
                "good_speed_fraction": float(np.mean(speed >= GOOD * PAPER_SPEED - 1e-9)),
                "fall_rate_mean": float(np.mean([m["fall_rate"] for m in metrics])),
                "optimal_return": metrics[0]["optimal_return"],
                "optimal_gain": metrics[0]["optimal_gain"],
            }
        )
    return rows


def closest(rows: Sequence[dict]) -> dict:
    """Return the setting whose mean long-run speed is nearest the paper's 6 clicks/step."""
    return min(rows, key=lambda row: abs(row["speed_mean"] - PAPER_SPEED))


def figure(rows: Sequence[dict]):
    """Plot a column per factor: the greedy return ratio (top) and the long-run speed (bottom) at
    each level, mean and interval over the seeds, with the DP optimum and the paper's speed."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(14.0, 6.4), layout="constrained")
    axes = fig.subplots(2, len(FACTORS), squeeze=False)
    paper_row = rows[0]
    for column, factor in enumerate(FACTORS):
        members = sorted(
            [paper_row, *(r for r in rows if r["varied"] == factor)], key=lambda r: r[factor]
        )
        x = np.arange(len(members))
        labels = [f"{r[factor]:g}" + (" (paper)" if r is paper_row else "") for r in members]
        top, bottom = axes[0, column], axes[1, column]
        for ax, metric in ((top, "return_ratio"), (bottom, "speed")):
            mean = np.array([r[f"{metric}_mean"] for r in members])
            low = np.array([r[f"{metric}_low"] for r in members])
            high = np.array([r[f"{metric}_high"] for r in members])
            ax.errorbar(x, mean, yerr=[mean - low, high - mean], fmt="o", capsize=4)
            ax.set_xticks(x, labels, fontsize=8)
            ax.set_xlim(-0.5, len(members) - 0.5)
        top.axhline(1.0, **plots.OPTIMUM_STYLE, label="DP optimum")
        optima = [r["optimal_gain"] for r in members]
        bottom.plot(x, optima, "_", color="black", markersize=22, mew=1.5, label="DP optimum")
        bottom.axhline(PAPER_SPEED, color="tab:red", linestyle=":", label="paper: about 6")
        top.set_title(FACTOR_NAMES[factor], fontsize=10)
        bottom.set_xlabel(FACTOR_NAMES[factor])
    axes[0, 0].set_ylabel("greedy 10-step return / DP optimum")
    axes[1, 0].set_ylabel("long-run speed (clicks/step)")
    axes[0, 0].legend(fontsize=8)
    axes[1, 0].legend(fontsize=8)
    for row in axes:
        plots.share_y(list(row))
    n = paper_row["seeds"]
    return plots.titled(
        fig,
        f"Cooperative Q-learning on Kafka: one factor at a time around the paper's setting "
        f"({n} seeds each, mean and {100 * CONFIDENCE:g}% interval)",
    )


def write(rows: Sequence[dict], out: Path) -> list[str]:
    header = list(rows[0])
    write_csv(out / FILES["table"], header, [[row[h] for h in header] for row in rows])
    plots.save_png(figure(rows), out / FILES["figure"])
    return list(FILES.values())
