"""The paper's Kafka experiment learned on the MuJoCo body, at 20 seeds per tabular learner.

Every tabular learner (:data:`agents.registry.TABULAR_LEARNERS`) learns the paper's experiment
(``share="roles"``, linear ``p_explore``, 3000 steps of 10-step episodes from BCBCBC) on
``KafkaPhysics``, all its seeds in one batch (:func:`agents.batched.learn_seeds` steps their
bodies together). Each greedy controller is then scored on the body (rollouts from BCBCBC,
:mod:`benchmarks.reproduce.body`) and exactly on the kinematic model
(:mod:`benchmarks.reproduce.scoring`), against the model's DP optimum; the DP tripod's own policy
walked on the body is the reference (what a perfect learner's controller scores there).
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

import numpy as np

from agents.batched import learn_seeds
from agents.registry import TABULAR_LEARNERS
from benchmarks.files import write_csv, write_text
from benchmarks.reproduce import body, kafka, scoring
from benchmarks.reproduce.experiment import Claim, Context, Section
from benchmarks.reproduce.experiments.seeds_at_optimum import TOLERANCE, wilson
from benchmarks.reproduce.jobs import Job, Timer
from benchmarks.reproduce.markdown import table
from benchmarks.reproduce.physics import BODY_STEP_COST, IMPORT_COST, rollouts_for
from benchmarks.sweep import plots
from benchmarks.sweep.aggregate import mean_interval
from hexapod_envs import kafka_physics_v0, kafka_v0

ID = "body_seeds"
TITLE = "The Kafka experiment learned on the body, every tabular learner at full seeds"
NEEDS = ()
OPT_IN = False


@dataclasses.dataclass(frozen=True)
class Budget:
    """What learning on the body for every tabular learner spends."""

    seeds: int
    """Seeds per learner, all learned in one batch on the body."""
    steps: int
    """Learning steps of every run (the paper's 3000)."""
    body_steps: int
    """Steps of each controller's long run on the body (its first 10 are the scored episode)."""


BUDGETS = {
    "full": Budget(seeds=20, steps=kafka.STEPS, body_steps=100),
    "quick": Budget(seeds=5, steps=kafka.STEPS, body_steps=100),
    "smoke": Budget(seeds=2, steps=30, body_steps=10),
}
FILES = {"table": "body_seeds.md", "csv": "body_seeds.csv", "figure": "body_seeds.png"}
CONFIDENCE = 0.95


def learned_on_body(name: str, seed: int, n: int, steps: int, body_steps: int) -> dict[str, Any]:
    """The paper's experiment for ``name`` on the body, seeds ``seed .. seed + n - 1`` in one
    batch: each controller's return ratio and speed on the body, its return ratio on the model,
    and the CPU seconds of learning and of scoring."""
    with Timer() as learning:
        learners = learn_seeds(
            name,
            kafka_physics_v0.parallel_env(),
            range(seed, seed + n),
            steps=steps,
            **kafka.hyperparameters(),
        )
    model = kafka_v0.parallel_env().model  # KafkaPhysics is the Kafka preset on the body
    controllers = [learner.greedy_controller() for learner in learners]
    with Timer() as scoring_time:
        on_model = scoring.score(model, controllers, kafka.HORIZON, body_steps)
        on_body = body.score(
            model, controllers, kafka.HORIZON, body_steps, rollouts=rollouts_for(model)
        )
    return {
        "body_ratio": [s["return_ratio"] for s in on_body],
        "body_speed": [s["speed"] for s in on_body],
        "model_ratio": [s["return_ratio"] for s in on_model],
        "learn_cpu": learning.seconds.cpu,
        "score_cpu": scoring_time.seconds.cpu,
    }


def tripod_on_body(body_steps: int) -> dict[str, Any]:
    """The DP optimum's policy (the tripod from BCBCBC) walked on the body: its return ratio."""
    from hexapod_envs.analysis import solve_average_reward

    model = kafka_v0.parallel_env().model
    policy = solve_average_reward(model).policy[None]
    rollouts = rollouts_for(model)
    policies = np.repeat(policy, rollouts, axis=0)
    walked = body.walk_policies(model, policies, max(kafka.HORIZON, body_steps))
    scores = body.measured(model, policies, walked, kafka.HORIZON, body_steps, rollouts)
    return {"body_ratio": scores[0]["return_ratio"], "body_speed": scores[0]["speed"]}


def jobs(context: Context) -> list[Job]:
    """One job per learner (its seeds learned in one batch), and the DP tripod's walk."""
    budget = context.budget
    n = context.seeds or budget.seeds
    walk = budget.body_steps * rollouts_for(kafka_v0.parallel_env().model)
    cost = IMPORT_COST + n * (budget.steps + walk) * BODY_STEP_COST
    learned = [
        Job(
            f"{plots.learner_name(name)} learned on the body, {n} seeds",
            f"{__name__}:learned_on_body",
            (name, context.seed, n, budget.steps, budget.body_steps),
            cost,
        )
        for name in TABULAR_LEARNERS
    ]
    tripod = Job(
        "the DP tripod on the body",
        f"{__name__}:tripod_on_body",
        (budget.body_steps,),
        IMPORT_COST + walk * BODY_STEP_COST,
    )
    return [*learned, tripod]


def summary(name: str, result: dict[str, Any], rng: np.random.Generator) -> dict[str, Any]:
    """One learner's row: means with bootstrap intervals, the share at the optimum (model)."""
    ratio = np.array(result["body_ratio"])
    mean, low, high = mean_interval(ratio, rng, CONFIDENCE)
    model_ratio = np.array(result["model_ratio"])
    at = int((model_ratio >= 1 - TOLERANCE).sum())
    share_low, share_high = wilson(at, model_ratio.size)
    return {
        "learner": name,
        "seeds": int(ratio.size),
        "body_ratio": float(mean),
        "body_low": float(low),
        "body_high": float(high),
        "body_speed": float(np.mean(result["body_speed"])),
        "model_ratio": float(model_ratio.mean()),
        "at_optimum": at,
        "share": at / model_ratio.size,
        "share_low": share_low,
        "share_high": share_high,
        "learn_cpu": float(result["learn_cpu"]),
        "score_cpu": float(result["score_cpu"]),
    }


def finish(results: list[dict[str, Any]], context: Context, finished: dict) -> Section:
    """The table (Markdown and CSV), the figure and the section."""
    *learned, tripod = results
    rng = np.random.default_rng(context.seed)
    rows = [summary(n, r, rng) for n, r in zip(TABULAR_LEARNERS, learned, strict=True)]
    out = Path(context.out)
    header = ["learner", "seeds", "return ratio on the body [95% interval]",
              "speed on the body", "return ratio on the model",
              "optimal on the model [95% interval]", "learning CPU s"]  # fmt: skip
    lines = [
        [plots.learner_name(r["learner"]), r["seeds"],
         f"{r['body_ratio']:.3f} [{r['body_low']:.3f}, {r['body_high']:.3f}]",
         f"{r['body_speed']:.2f}", f"{r['model_ratio']:.3f}",
         f"{r['at_optimum']}/{r['seeds']} [{r['share_low']:.3f}, {r['share_high']:.3f}]",
         f"{r['learn_cpu']:.1f}"]
        for r in rows
    ]  # fmt: skip
    lines.append(
        ["the DP tripod's policy", "-", f"{tripod['body_ratio']:.3f}",
         f"{tripod['body_speed']:.2f}", "1.000", "-", "-"]
    )  # fmt: skip
    markdown_table = table(header, lines, "lrrrrrr")
    write_text(out / FILES["table"], markdown_table)
    write_csv(
        out / FILES["csv"],
        ["learner", "seeds", "body_ratio", "body_low", "body_high", "body_speed", "model_ratio",
         "at_optimum", "share_low", "share_high", "learn_cpu", "score_cpu"],
        [[r[k] for k in ("learner", "seeds", "body_ratio", "body_low", "body_high",
                         "body_speed", "model_ratio", "at_optimum", "share_low", "share_high",
                         "learn_cpu", "score_cpu")] for r in rows],
    )  # fmt: skip
    plots.save_png(figure(rows, tripod["body_ratio"]), out / FILES["figure"])
    cpu = sum(r["learn_cpu"] + r["score_cpu"] for r in rows)
    n = rows[0]["seeds"]
    text = (
        f"{markdown_table}\n![return ratio on the body]({FILES['figure']})\n\n"
        f"{n} seeds per learner, learned on the body in one batch each: {cpu:.1f} CPU s in all "
        f"(learning and scoring), {cpu / len(rows):.1f} s per learner.\n"
    )
    claim = Claim(
        f"the paper's Kafka experiment learned on the body ({n} seeds per tabular learner), "
        "greedy return / optimum there",
        "-",
        ", ".join(f"{plots.learner_name(r['learner'])} {r['body_ratio']:.2f}" for r in rows)
        + f" (the DP tripod's policy: {tripod['body_ratio']:.2f})",
    )
    results_out = {"rows": rows, "tripod": tripod, "cpu": cpu}
    return Section(ID, TITLE, text, results_out, list(FILES.values()), [claim])


def figure(rows: list[dict[str, Any]], tripod: float):
    """Each learner's mean return ratio on the body with its interval, and the DP tripod's."""
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4))
    y = np.arange(len(rows))
    mean = np.array([r["body_ratio"] for r in rows])
    error = np.array(
        [[r["body_ratio"] - r["body_low"], r["body_high"] - r["body_ratio"]] for r in rows]
    )
    ax.barh(y, mean, xerr=error.T, color="tab:green", capsize=3)
    ax.axvline(tripod, color="k", linestyle="--", label="the DP tripod's policy")
    ax.set_yticks(y, [plots.learner_name(r["learner"]) for r in rows])
    ax.invert_yaxis()
    ax.set_xlabel("greedy return / optimum, on the body")
    ax.set_title(f"Kafka learned on the body, {rows[0]['seeds']} seeds per learner")
    ax.legend(loc="lower right", fontsize=8)
    fig.tight_layout()
    return fig
