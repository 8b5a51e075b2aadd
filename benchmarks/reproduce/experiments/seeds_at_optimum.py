"""Which learner walks from every seed: the share of seeds whose greedy controller is optimal.

Every tabular learner (:data:`agents.registry.TABULAR_LEARNERS`) learns the paper's experiment
(one table per leg role, ``p_explore`` linear from 1 to 0, the paper's 3000 steps) for many seeds
in one batch (:func:`agents.batched.learn_seeds`), at its own defaults and, for the learners whose
own hyperparameters were searched (:data:`TUNED`), at the best setting found, on two variants:

- ``Kafka``: 3 zones, full coupling, 10-step episodes from BCBCBC (the paper's section 5);
- ``Cruse``: 4 zones, sparse coupling, 100-step episodes from random joint states (Figure 3's
  variant), at the same 3000 steps.

A seed is *at the optimum* when its greedy controller's expected episode return
(:mod:`benchmarks.reproduce.scoring`, exact) is the DP optimum's (within ``TOLERANCE``); the
share of such seeds has a Wilson score interval. On Cruse, where every start is scored, a
controller whose mirrored legs share a table cannot be optimal: a mirror-symmetric start stays
symmetric under it, and the optimum from there breaks the symmetry.

The exploration bound: a learner can tell that the tripod's action is best where its run tried
it. Each run counts the cells it updated (the ``(observation, action)`` of every agent's step);
a seed has *tried the tripod* when it tried every cell the tripod cycle
(:func:`hexapod_envs.analysis.tripod_cycle`) uses. Its share bounds the share at the optimum of
every learner that prefers only actions it tried; the table also counts the seeds at the
optimum that had not tried it all (a greedy tie that fell on the tripod's action untried).
"""

from __future__ import annotations

import dataclasses
import functools
from pathlib import Path
from typing import Any

import numpy as np

from agents.base import TabularLearner, TransitionBatch
from agents.batched import learn_seeds
from agents.layout import TableLayout
from agents.registry import LEARNERS, TABULAR_LEARNERS
from benchmarks.files import write_csv, write_text
from benchmarks.reproduce import kafka, scoring
from benchmarks.reproduce.experiment import Claim, Context, Section
from benchmarks.reproduce.jobs import Job
from benchmarks.reproduce.markdown import table
from benchmarks.sweep import plots
from hexapod_envs import cruse_v0, kafka_v0
from hexapod_envs.analysis import tripod_cycle

ID = "seeds_at_optimum"
TITLE = "Which learner walks from every seed: the share of seeds at the optimum"
NEEDS = ()
OPT_IN = False


@dataclasses.dataclass(frozen=True)
class Budget:
    """What learning every learner and setting on both variants spends."""

    seeds: int
    """Seeds per learner, setting and variant."""
    steps: int
    """Learning steps of every run (the paper's 3000)."""


BUDGETS = {
    "full": Budget(seeds=200, steps=kafka.STEPS),
    "quick": Budget(seeds=50, steps=kafka.STEPS),
    "smoke": Budget(seeds=6, steps=300),
}

VARIANTS = {"Kafka": kafka_v0, "Cruse": cruse_v0}
"""The variants learned on: name -> env module."""
TUNED = {
    "hysteretic_q": {"alpha": 0.6, "beta": 0.005, "initial_value": 30.0},
    "lenient_q": {"alpha": 0.7, "initial_value": 10.0},
    "fmq": {"alpha": 0.1, "weight": 0.3},
}
"""The best setting found for each learner by a small search of its own hyperparameters on Kafka
(3000 steps, ``gamma`` 0.9 throughout), measured on Kafka only: on seeds 0-199, hysteretic
``alpha`` in {0.1, 0.2, 0.3, 0.5, 0.7, 1} x ``beta`` in {0, 0.001, 0.003, 0.005, 0.01, 0.02, 0.03},
lenient ``decay`` in {0.9, 0.97, 0.99, 0.995, 0.999} x ``lenience`` in {0.1, 1} x ``alpha`` in
{0.1, 0.3, 0.5, 0.7}, FMQ ``weight`` in {0, 0.3, 1, 3, 10} x ``alpha`` in {0.1, 0.3, 0.9}; then on
seeds 0-399, hysteretic ``alpha`` in {0.4, 0.5, 0.6} x ``beta`` in {0.003, 0.005, 0.01} x
``initial_value`` in {0, 10, 30} and lenient ``alpha`` in {0.6, 0.7, 0.8} x ``initial_value`` in
{0, 10}. An optimistic start (30, half the optimal return) makes every untried action look
better than a tried poor one."""
TOLERANCE = 1e-9
"""A return ratio of at least ``1 - TOLERANCE`` is the optimum."""
WILSON_Z = 1.959964
"""The normal quantile of a 95% interval."""
FILES = {
    "table": "seeds_at_optimum.md",
    "csv": "seeds_at_optimum.csv",
    "figure": "seeds_at_optimum.png",
}
COST_PER_SEED = {"Kafka": 3.5e-3, "Cruse": 1e-2}
"""Measured CPU seconds per seed of a job at the paper's 3000 steps (on Cruse most of it is
scoring every one of its 4096 starts)."""


def wilson(successes: int, n: int, z: float = WILSON_Z) -> tuple[float, float]:
    """Return the Wilson score interval of a share ``successes / n``."""
    if n == 0:
        return 0.0, 1.0
    p = successes / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z / (1 + z * z / n) * np.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    # clipped to [0, 1] and around p (at p = 0 or 1 one end is p, up to rounding)
    return float(min(p, max(0.0, centre - half))), float(max(p, min(1.0, centre + half)))


@functools.cache
def counting_visits(cls: type[TabularLearner]) -> type[TabularLearner]:
    """Return ``cls`` that also counts, in the array ``visits``, how often it updated every cell
    (its learning is unchanged: nothing reads ``visits``)."""

    class Counting(cls):
        def initial_arrays(self) -> dict[str, np.ndarray]:
            visits = np.zeros((self.layout.n_rows, self.layout.n_columns))
            return {**super().initial_arrays(), "visits": visits}

        def update_batch(self, arrays: dict[str, np.ndarray], batch: TransitionBatch) -> None:
            super().update_batch(arrays, batch)
            arrays["visits"].ravel()[batch.cells(arrays["visits"])] += 1.0

    Counting.__name__ = Counting.__qualname__ = f"Counting{cls.__name__}"
    return Counting


def tripod_cells(env) -> tuple[np.ndarray, np.ndarray]:
    """Return the rows and actions (of the role-shared layout) that the tripod cycle uses: every
    leg's observation in every state of the cycle and the action that takes it to its next zone."""
    model = env.model
    layout = TableLayout.from_env(env, "roles")
    zones = model.decode_state(tripod_cycle(model))  # [T, L]
    after = np.roll(zones, -1, axis=0)
    legs = np.arange(model.n_legs)
    moves = model.leg_next[legs[:, None], zones[..., None], np.arange(model.n_actions)]  # [T, L, A]
    actions = np.argmax(moves == after[..., None], axis=-1)
    rows = layout.agent_start[None, :] + model.observe_index(zones)
    return rows.ravel(), actions.ravel()


def measure(variant: str, name: str, options: dict[str, Any], seed: int, n: int, steps: int):
    """Learn ``name`` with ``options`` on ``variant`` for seeds ``seed .. seed + n - 1``: each
    seed's return ratio and whether it tried every tripod cell."""
    env = VARIANTS[variant].parallel_env()
    model = env.model
    learners = learn_seeds(
        counting_visits(LEARNERS[name]),
        env,
        range(seed, seed + n),
        steps=steps,
        **kafka.hyperparameters(**options),
    )
    scores = scoring.score(
        model, [learner.greedy_controller() for learner in learners], env.max_cycles, 1
    )
    rows, actions = tripod_cells(env)
    tried = [bool((learner.arrays["visits"][rows, actions] > 0).all()) for learner in learners]
    return {
        "ratio": [s["return_ratio"] for s in scores],
        "tried": tried,
    }


def settings(variant: str) -> list[tuple[str, dict[str, Any]]]:
    """Return every (learner, options) measured on ``variant``: each learner at its defaults, then
    (on Kafka, where they were searched) the tuned ones."""
    tuned = TUNED.items() if variant == "Kafka" else ()
    return [(name, {}) for name in TABULAR_LEARNERS] + [
        (name, dict(options)) for name, options in tuned
    ]


def label(name: str, options: dict[str, Any]) -> str:
    """Return ``"hysteretic Q"`` or ``"hysteretic Q (alpha 0.5, beta 0.01)"``."""
    text = ", ".join(f"{key} {value:g}" for key, value in options.items())
    return plots.learner_name(name) + (f" ({text})" if text else "")


def jobs(context: Context) -> list[Job]:
    """Return one job per variant and setting."""
    budget = context.budget
    n = context.seeds or budget.seeds
    return [
        Job(
            f"{label(name, options)} on {variant}, {n} seeds",
            f"{__name__}:measure",
            (variant, name, options, context.seed, n, budget.steps),
            0.3 + COST_PER_SEED[variant] * n * budget.steps / kafka.STEPS,
        )
        for variant in VARIANTS
        for name, options in settings(variant)
    ]


def summary(variant: str, name: str, options: dict, result: dict[str, Any]) -> dict[str, Any]:
    """Return the row of one variant and setting: counts, shares, intervals."""
    ratio = np.array(result["ratio"])
    tried = np.array(result["tried"], dtype=bool)
    at = ratio >= 1 - TOLERANCE
    n = int(ratio.size)
    low, high = wilson(int(at.sum()), n)
    tried_low, tried_high = wilson(int(tried.sum()), n)
    return {
        "variant": variant,
        "learner": name,
        "options": options,
        "label": label(name, options),
        "seeds": n,
        "at_optimum": int(at.sum()),
        "share": float(at.mean()),
        "share_low": low,
        "share_high": high,
        "mean_ratio": float(ratio.mean()),
        "tried_tripod": int(tried.sum()),
        "tried_share": float(tried.mean()),
        "tried_low": tried_low,
        "tried_high": tried_high,
        "optimal_untried": int((at & ~tried).sum()),
    }


def finish(results: list[dict[str, Any]], context: Context, finished: dict) -> Section:
    """Return the table (Markdown and CSV), the figure and the section."""
    keys = [(variant, *setting) for variant in VARIANTS for setting in settings(variant)]
    rows = [summary(*key, result) for key, result in zip(keys, results, strict=True)]
    out = Path(context.out)
    header = ["variant", "learner", "seeds", "at the optimum", "share [95% interval]",
              "mean return ratio", "tried every tripod cell", "optimal, not all tried"]  # fmt: skip
    lines = [
        [r["variant"], r["label"], r["seeds"], r["at_optimum"],
         f"{r['share']:.3f} [{r['share_low']:.3f}, {r['share_high']:.3f}]",
         f"{r['mean_ratio']:.3f}", f"{r['tried_share']:.3f} [{r['tried_low']:.3f}, "
         f"{r['tried_high']:.3f}]", r["optimal_untried"]]
        for r in rows
    ]  # fmt: skip
    markdown_table = table(header, lines, "llrrrrrr")
    write_text(out / FILES["table"], markdown_table)
    write_csv(
        out / FILES["csv"],
        [*header[:3], "at_optimum", "share", "share_low", "share_high", "mean_ratio",
         "tried_share", "optimal_untried"],
        [[r["variant"], r["label"], r["seeds"], r["at_optimum"], r["share"], r["share_low"],
          r["share_high"], r["mean_ratio"], r["tried_share"], r["optimal_untried"]]
         for r in rows],
    )  # fmt: skip
    plots.save_png(figure(rows), out / FILES["figure"])
    kafka_rows = [r for r in rows if r["variant"] == "Kafka"]
    best = max(kafka_rows, key=lambda r: (r["share"], r["mean_ratio"]))
    results_out = {
        "rows": rows,
        "best": {key: best[key] for key in ("learner", "options", "share", "share_low")},
    }
    text = (
        f"{markdown_table}\n![share of seeds at the optimum]({FILES['figure']})\n\n"
        f"The best on Kafka: **{best['label']}**, {best['at_optimum']}/{best['seeds']} seeds at "
        f"the optimum ({best['share']:.3f}, 95% interval [{best['share_low']:.3f}, "
        f"{best['share_high']:.3f}]) within {context.budget.steps} steps. On Cruse no controller "
        "whose mirrored legs share a table is "
        "optimal over every start (a mirror-symmetric start stays symmetric), so its share is 0 "
        "by construction; its mean return ratio compares the learners there.\n"
    )
    claim = Claim(
        "the share of seeds whose greedy controller is optimal (Kafka, best learner)",
        "-",
        f"{best['label']}: {best['share']:.3f} [{best['share_low']:.3f}, {best['share_high']:.3f}]",
    )
    return Section(ID, TITLE, text, results_out, list(FILES.values()), [claim])


def figure(rows: list[dict[str, Any]]):
    """Plot the share of seeds at the optimum per learner and setting, with Wilson intervals, and
    the share that tried every tripod cell, one panel per variant."""
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(VARIANTS), figsize=(12, 5), squeeze=False)
    for ax, variant in zip(axes[0], VARIANTS, strict=True):
        mine = [r for r in rows if r["variant"] == variant]
        y = np.arange(len(mine))
        share = np.array([r["share"] for r in mine])
        error = np.array(
            [[r["share"] - r["share_low"], r["share_high"] - r["share"]] for r in mine]
        )
        ax.barh(y, share, xerr=error.T, color="tab:blue", capsize=3, label="at the optimum")
        ax.plot([r["tried_share"] for r in mine], y, "k|", markersize=14, label="tried the tripod")
        ax.axvline(0.95, color="tab:red", linestyle=":", label="95% of seeds")
        ax.set_yticks(y, [r["label"] for r in mine])
        ax.set_xlim(0, 1.02)
        ax.set_xlabel("share of seeds")
        ax.set_title(f"{variant}: {mine[0]['seeds']} seeds")
        ax.invert_yaxis()
    handles, labels = axes[0][0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=3, fontsize=8)
    fig.tight_layout(rect=(0, 0.06, 1, 1))
    return fig
