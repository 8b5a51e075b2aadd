"""On the MuJoCo body: what of the paper's controllers and learners survives mass, servos, friction
and contact.

Measures, beside the kinematic model (:mod:`benchmarks.reproduce.physics` and its companions):
the DP tripod and φ_tripod walked on both; the paper's Kafka experiment learned on the body for
every tabular learner; the baselines' tables walked on the body, random tables giving the floor;
the agreement of the two on random steps; a GIF of the DP tripod on the belt. Writes
``physics*``; results: whether the body is deterministic, the rollouts per controller, the walks'
length, the tripods on both, the agreement (by number of zones), a line per learner and where it
learned (``learned_on``: ``"model"``, ``"body"`` or ``"-"``, scores under ``"model"`` and
``"body"``) and the rankings. Needs Figure 3 (φ_tripod and its initial condition); the tables it
walks on the body are the baselines' first seeds, learned again in its own job.

The runs learned on the body are the baselines' first seeds (their learner seeds,
:func:`benchmarks.sweep.runner.run_seeds`), on ``KafkaPhysics``; the section's ``data`` carries
them to :mod:`~benchmarks.reproduce.experiments.body_seeds` (``"body_runs"``: their rows),
which learns nothing again.
"""

from __future__ import annotations

from dataclasses import dataclass

from agents.registry import TABULAR_LEARNERS
from benchmarks.reproduce import baselines, physics_files, physics_report
from benchmarks.reproduce.experiment import Claim, Context, Section, without
from benchmarks.reproduce.jobs import Job
from benchmarks.reproduce.kafka import LEARNER_OPTIONS, STEPS
from benchmarks.reproduce.physics import (
    BODY_STEP_COST,
    FRAME_COST,
    GIF,
    IMPORT_COST,
    LEARNER_COST,
    PAIR_COST,
)
from benchmarks.reproduce.physics_walks import walks
from benchmarks.reproduce.training import kafka_spec
from benchmarks.sweep import plots

ID = "physics"
TITLE = "On the MuJoCo body: what survives mass, servos, friction and contact"
NEEDS = ("figure3",)
OPT_IN = False
TEXTS = ("gait", "markdown", "files")
"""What the files and the report hold, not results.json."""
JOBS = "benchmarks.reproduce.physics"
"""The module of the experiment's job functions."""


@dataclass(frozen=True)
class Budget:
    """What the physics experiment spends (a part set to 0 is left out)."""

    steps: int
    """Training steps of every learner (the paper's 3000 but in smoke tests)."""
    long_run_steps: int
    """The baselines' long runs (the runs learned again here are theirs)."""
    body_steps: int
    """Steps of a walk on the body: the tripods' and every controller's long run there."""
    seeds: int
    """Seeds per tabular learner of the paper's experiment learned on the body, the baselines'
    first (0: none; ``--n-seeds`` caps it), each learner's in one batch."""
    transfer_seeds: int
    """At most this many of the baselines' first seeds per tabular learner walked on the body
    (0: none; ``--n-seeds`` caps it; no more than the baselines' own seeds)."""
    agreement_pairs: int
    """Random (joint state, joint action) pairs on which the model and the body are compared, per
    number of zones (0: none)."""
    gif_steps: int
    """Decision steps of the GIF of the DP tripod on the belt (0: none)."""


BUDGETS = {
    "full": Budget(steps=STEPS, long_run_steps=1000, body_steps=100, seeds=20, transfer_seeds=20,
                   agreement_pairs=2000, gif_steps=8),
    "quick": Budget(steps=STEPS, long_run_steps=300, body_steps=100, seeds=0, transfer_seeds=0,
                    agreement_pairs=0, gif_steps=0),
    "smoke": Budget(steps=200, long_run_steps=50, body_steps=12, seeds=2, transfer_seeds=2,
                    agreement_pairs=20, gif_steps=1),
}  # fmt: skip


def jobs(context: Context) -> list[Job]:
    """Return the experiment's jobs at its budget (none for a part the budget sets to 0)."""
    budget, seed = context.budget, context.seed
    jobs = []
    steps, long_run, walk = budget.steps, budget.long_run_steps, budget.body_steps
    n = min(context.seeds or budget.seeds, budget.seeds)
    for name in TABULAR_LEARNERS if n else ():
        cost = IMPORT_COST + LEARNER_COST * steps / STEPS + n * (steps + walk) * BODY_STEP_COST
        last = "" if n == 1 else f"-{seed + n - 1}"
        label = f"{plots.learner_name(name)} learned on the body, seed {seed}{last}"
        arguments = (name, seed, n, steps, long_run, walk)
        jobs.append(Job(label, f"{JOBS}:learned_on_body", arguments, cost))
    m = min(context.seeds or budget.transfer_seeds, budget.transfer_seeds)
    if m:
        learning = sum(
            baselines.cost(kafka_spec(name, LEARNER_OPTIONS, seed, steps, long_run), m) * m
            for name in TABULAR_LEARNERS
        )
        cost = IMPORT_COST + learning + (len(TABULAR_LEARNERS) + 1) * m * walk * BODY_STEP_COST
        label = f"the baselines' tables on the body, seed {seed}-{seed + m - 1}"
        jobs.append(Job(label, f"{JOBS}:learned_on_model", (seed, m, steps, long_run, walk), cost))
    pairs = budget.agreement_pairs
    for zones in (3, 4) if pairs else ():
        label = f"the model against the body, {zones} zones, {pairs} pairs"
        cost = IMPORT_COST + pairs * PAIR_COST
        jobs.append(Job(label, f"{JOBS}:agreement", (zones, pairs, seed), cost))
    if budget.gif_steps:
        frames = budget.gif_steps * GIF["frames_per_step"] + 1
        label = "a GIF of the DP tripod on the belt"
        arguments = (budget.gif_steps, str(context.out))
        jobs.append(Job(label, f"{JOBS}:tripod_gif", arguments, IMPORT_COST + frames * FRAME_COST))
    return jobs


def finish(results: list, context: Context, finished: dict[str, Section]) -> Section:
    """Walk the tripods, write the tables and figures; the section and its claims."""
    steps = context.budget.body_steps
    walked = walks(finished["figure3"].results, steps, context.out)
    data = physics_files.write(results, walked, steps, context.seed, context.out)
    learned = [result for result in results if "learner" in result]
    return Section(
        ID,
        TITLE,
        physics_report.section(data),
        without(data, TEXTS),
        data["files"],
        [Claim(*row) for row in physics_report.claims(data)],
        {"body_runs": [row for result in learned for row in result["rows"]]},
    )
