"""The MuJoCo body as the reproduction uses it: lookup-table controllers walked on the body, many
at once, scored as :mod:`benchmarks.reproduce.scoring` scores them on the kinematic model.

The reproduction's jobs run on a pool of one process per core, whose workers set
``OMP_NUM_THREADS=1``: the body's robots then step on their worker's one thread
(:func:`hexapod_envs.physics.engine.default_threads`; MuJoCo's batch is bit for bit the same at any
thread count, so no result depends on it).

Scores on the body have the names and meanings of :data:`scoring.METRICS`, measured by rollouts:
every controller walks a long run of ``steps`` steps from the variant's start, and its greedy
return is the reward of the first ``horizon`` of them (an episode: the body starts every episode
from the same settled posture). When the body draws no random numbers (no action failures, no
reset noise, a fixed start: :meth:`PhysicsRobotBatch.draws_random`) the physics is deterministic
and one rollout is the score; otherwise scores are means over ``rollouts`` seeded rollouts. The
optima they are divided by are the kinematic model's: the body's reward is in the model's clicks,
so the model's optimum is the reference on the body too (docs/design.md §8).
"""

from __future__ import annotations

import numpy as np

from agents.controller import LookupTableController
from benchmarks.reproduce import scoring
from hexapod_envs.model import HexapodModel
from hexapod_envs.physics import PhysicsParams, PhysicsRobotBatch, walk_body
from hexapod_envs.simulator import RobotBatch
from hexapod_envs.walking import Walk, walk


def walk_policies(
    model: HexapodModel,
    policies: np.ndarray,
    steps: int,
    *,
    init=None,
    seed: int = 0,
    params: PhysicsParams | None = None,
) -> Walk:
    """Robot ``i`` walks the joint policy ``policies[i]`` (``[n, n_states]`` joint actions) on the
    body for ``steps`` steps from ``init`` (the model's start by default), every draw from
    ``seed``."""
    return walk_body(
        model, policies, steps, params=params, init=init, robots=len(policies), seed=seed
    )


def model_walk(model: HexapodModel, policies: np.ndarray, steps: int, init=None) -> Walk:
    """Walk as :func:`walk_policies` does, on the kinematic model (no action failures): the same
    record, exact."""
    robots, rng = RobotBatch(model, len(policies)), np.random.default_rng(0)
    robots.reset(rng, init)
    return walk(robots, policies, steps, rng)


def draws_random(model: HexapodModel, params: PhysicsParams | None = None) -> bool:
    """Whether the body of ``model`` draws random numbers (then one rollout is not a score)."""
    return PhysicsRobotBatch(model, 1, params).draws_random()


def score(
    model: HexapodModel,
    controllers: list[LookupTableController],
    horizon: int,
    steps: int,
    *,
    rollouts: int = 1,
    seed: int = 0,
) -> list[dict[str, float]]:
    """Return the metrics of :data:`scoring.METRICS` of each controller on the body of ``model``
    (see the module docstring), in order: episodes of ``horizon`` steps, long runs of ``steps``,
    each the mean over ``rollouts`` rollouts drawn from ``seed``."""
    if not controllers:
        return []
    policies = np.repeat(scoring.policies(model, controllers), rollouts, axis=0)
    walked = walk_policies(model, policies, max(horizon, steps), seed=seed)
    return measured(model, policies, walked, horizon, steps, rollouts)


def measured(
    model: HexapodModel,
    policies: np.ndarray,
    walked: Walk,
    horizon: int,
    steps: int,
    rollouts: int = 1,
) -> list[dict[str, float]]:
    """Return the metrics of :func:`score` from the walks of ``policies`` (``[n * rollouts,
    n_states]``, each policy's rollouts together), of at least ``max(horizon, steps)`` steps."""
    zones = model.decode_state(walked.states[:steps])  # [T, N, L]
    actions = model.decode_action(policies[np.arange(len(policies)), walked.states[:steps]])
    kept = model.leg_next[np.arange(model.n_legs), zones, actions] == zones
    values = {
        "greedy_return": walked.reward[:horizon].sum(axis=0),
        "speed": walked.clicks[:steps].mean(axis=0),
        "reward_rate": walked.reward[:steps].mean(axis=0),
        "fall_rate": walked.fallen[:steps].mean(axis=0),
        "standstill": kept.all(axis=-1).mean(axis=0),
    }
    n = len(policies) // rollouts
    means = {name: value.reshape(n, rollouts).mean(axis=1) for name, value in values.items()}
    return scoring.with_optima(model, horizon, means)
