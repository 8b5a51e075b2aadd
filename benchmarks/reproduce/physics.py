"""The physics experiment's names and jobs: the paper's controllers and learners on the MuJoCo body
beside the kinematic model (the body: docs/design.md §8 and the README's "Physics").

Each job is a top-level function on plain arguments, run on the reproduction's pool:
:func:`learned_on_body` (the paper's Kafka experiment learned on ``KafkaPhysics`` for a tabular
learner, batched over seeds: the baselines' runs, on the body), :func:`learned_on_model` (the
baselines' tabular runs learned again as the baselines learn them, and random tables, walked on
the body), :func:`agreement` (:func:`hexapod_envs.physics.measure_agreement`) and
:func:`tripod_gif`. Every controller is scored on both: exactly on the model
(:mod:`benchmarks.reproduce.scoring`), by rollouts on the body (:mod:`benchmarks.reproduce.body`),
against the model's DP optimum. The tripods' walks are :mod:`~benchmarks.reproduce.physics_walks`,
the summaries :mod:`~benchmarks.reproduce.physics_summary`, the tables and figures
:mod:`~benchmarks.reproduce.physics_files`, the report's section
:mod:`~benchmarks.reproduce.physics_report`, the experiment
:mod:`benchmarks.reproduce.experiments.physics`.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

from agents.registry import TABULAR_LEARNERS
from benchmarks.reproduce import baselines, body, scoring
from benchmarks.reproduce.kafka import HORIZON, LEARNER_OPTIONS, random_controller
from benchmarks.reproduce.training import kafka_spec
from benchmarks.sweep import runner
from benchmarks.sweep.plugins import env_id
from benchmarks.sweep.results import make_row
from hexapod_envs import kafka_v0

FILES = {
    "table": "physics.md",
    "runs": "physics_runs.csv",
    "scores": "physics_scores.png",
    "curves": "physics_curves.png",
    "gaits": "physics_gaits.txt",
    "gait_kafka": "physics_gait_kafka.png",
    "gait_cruse": "physics_gait_cruse.png",
    "gif": "physics_tripod.gif",
}
GIF = {"frames_per_step": 4, "width": 320, "height": 240}
"""The GIF's frames: 8 steps of these are about 340 KB."""
ROLLOUTS = 5
"""Seeded rollouts per controller on a body that draws random numbers (one otherwise)."""
MODEL, BODY = "model", "body"
"""Where a controller learned, and where it is scored: their ids in results.json."""
PLACES = {MODEL: "the model", BODY: "the body"}
"""Each place in words, as the report, the tables and the figures name it."""
SCORED = ("return_ratio", "speed", "fall_rate")
"""The metrics compared on the model and on the body."""
TRIPOD = "the DP tripod"
PHI_TRIPOD = "φ_tripod"

IMPORT_COST = 0.5
"""Estimated CPU seconds of importing MuJoCo and compiling the body in a worker."""
BODY_STEP_COST = 0.65e-3
"""Estimated CPU seconds of one robot's decision step on the body (resets included): 20 seeds of
the paper's 3000 steps learned in about 38 CPU s, their 100-step walks in about 1.1."""
LEARNER_COST = 1.8
"""Estimated CPU seconds of a learner's own work in a batched run of the paper's 3000 steps."""
PAIR_COST = 3.1e-3
"""Estimated CPU seconds of one pair of measure_agreement (a reset, a settle and a step)."""
FRAME_COST = 0.025
"""Estimated CPU seconds of one GIF frame (rendered and encoded)."""


def body_spec(name: str, seed: int, steps: int, long_run_steps: int):
    """Return the baselines' run of ``name`` with ``seed`` (:func:`kafka_spec`), on
    ``KafkaPhysics``."""
    spec = kafka_spec(name, LEARNER_OPTIONS, seed, steps, long_run_steps)
    return dataclasses.replace(spec, env=env_id("KafkaPhysics"))


def rollouts_for(model) -> int:
    """Rollouts per controller on the body of ``model``: one when it draws no random numbers."""
    return ROLLOUTS if body.draws_random(model) else 1


def _rows(specs, controllers, curves, model, body_steps: int) -> list[dict[str, Any]]:
    """A sweep row per controller (its scores on the body as ``metrics``) with its exact scores on
    the model as ``model_metrics``: 10-step episodes from BCBCBC, long runs of ``body_steps`` on
    both (the specs' ``eval_steps`` are the baselines', which these runs are)."""
    on_model = scoring.score(model, controllers, HORIZON, body_steps)
    on_body = body.score(model, controllers, HORIZON, body_steps, rollouts=rollouts_for(model))
    return [
        {**make_row(spec.key, spec.to_dict(), b, curve, {}), "model_metrics": m}
        for spec, curve, m, b in zip(specs, curves, on_model, on_body, strict=True)
    ]


def learned_on_body(
    name: str, seed: int, n: int, steps: int, long_run_steps: int, body_steps: int
) -> dict[str, Any]:
    """Return the paper's experiment for tabular learner ``name`` on the body, seeds ``seed .. seed
    + n - 1``, learned in one batch: ``{"learner": name, "rows": a row per seed}`` (:func:`_rows`).
    """
    specs = [body_spec(name, s, steps, long_run_steps) for s in range(seed, seed + n)]
    trained, _ = runner.train_batch(specs)
    controllers = [learner.greedy_controller() for learner, _ in trained]
    curves = [curve for _, curve in trained]
    model = kafka_v0.parallel_env().model  # KafkaPhysics is the Kafka preset on the body
    return {"learner": name, "rows": _rows(specs, controllers, curves, model, body_steps)}


def learned_on_model(
    seed: int, n: int, steps: int, long_run_steps: int, body_steps: int
) -> dict[str, Any]:
    """Return the baselines' runs of every tabular learner, seeds ``seed .. seed + n - 1``, learned
    as the baselines learn them, and random tables of the same seeds: ``{"rows": a row each}``
    (:func:`_rows`)."""
    model = kafka_v0.parallel_env().model
    rows = []
    for name in TABULAR_LEARNERS:
        specs = [
            kafka_spec(name, LEARNER_OPTIONS, s, steps, long_run_steps)
            for s in range(seed, seed + n)
        ]
        trained, _ = runner.train_batch(specs)
        controllers = [learner.greedy_controller() for learner, _ in trained]
        rows += _rows(specs, controllers, [curve for _, curve in trained], model, body_steps)
    randoms = baselines.random_specs(seed, n, long_run_steps)
    controllers = [random_controller(spec.seed) for spec in randoms]
    empty = runner.episode_curve(None, [], 0)
    return {"rows": rows + _rows(randoms, controllers, [empty] * n, model, body_steps)}


def agreement(zones: int, pairs: int, seed: int) -> dict[str, Any]:
    """Measure the agreement (:func:`~hexapod_envs.physics.measure_agreement`) over ``pairs`` pairs
    drawn from ``seed`` (one robot at a time: one thread), with the agreement that independent falls
    at the same two rates would have (``chance``): ``{"agreement": {"N zones": figures}}``."""
    from hexapod_envs import HexapodConfig, HexapodModel
    from hexapod_envs.physics import measure_agreement

    measured = measure_agreement(
        HexapodModel(HexapodConfig(zones=zones)), pairs=pairs, seed=seed, batch=1
    )
    figures = {**dataclasses.asdict(measured), "chance": measured.chance}
    return {"agreement": {f"{zones} zones": figures}}


def tripod_gif(steps: int, out: str) -> dict[str, Any]:
    """Write the GIF of the DP tripod walking ``steps`` steps from BCBCBC: ``{"files": [it]}``."""
    from hexapod_envs.physics import walk_gif

    model, solution = dp_tripod()
    walk_gif(Path(out) / FILES["gif"], model, solution.policy, steps=steps, **GIF)
    return {"files": [FILES["gif"]]}


def dp_tripod():
    """Kafka's model and its DP optimum (whose joint policy is the tripod from BCBCBC)."""
    from hexapod_envs.analysis import solve_average_reward

    model = kafka_v0.parallel_env().model
    return model, solve_average_reward(model)
