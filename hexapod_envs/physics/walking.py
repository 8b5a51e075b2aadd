"""Joint policies walked on the MuJoCo body, from a seed: :func:`hexapod_envs.walking.walk` on
physics robots made for the purpose."""

from __future__ import annotations

import numpy as np

from hexapod_envs import validation as check
from hexapod_envs.model import HexapodModel
from hexapod_envs.physics.params import PhysicsParams
from hexapod_envs.physics.robots import PhysicsRobotBatch
from hexapod_envs.walking import Walk, walk


def walk_body(
    model: HexapodModel,
    policy: np.ndarray,
    steps: int,
    *,
    params: PhysicsParams | None = None,
    init=None,
    robots: int = 1,
    seed: int = 0,
) -> Walk:
    """Walk ``robots`` new physics robots of ``model`` under ``policy`` for ``steps`` steps.

    Args:
        model: the variant whose body walks.
        policy: ``[n_states]`` joint actions for every robot, or ``[robots, n_states]``, robot
            ``i`` walking row ``i``.
        steps: decision steps, at least 1.
        params: the physical parameters (the defaults by default).
        init: where every robot starts (anything :meth:`HexapodModel.parse_init` takes; the
            model's start by default).
        robots: how many robots walk.
        seed: the seed of every draw (the reset's and the steps').

    Returns:
        The :class:`~hexapod_envs.walking.Walk` of :func:`~hexapod_envs.walking.walk`.

    Raises:
        ValueError: a bad policy, ``steps``, ``init`` or ``seed``.
    """
    batch = PhysicsRobotBatch(model, robots, params)
    rng = np.random.default_rng(check.seed("seed", seed))
    batch.reset(rng, init)
    return walk(batch, policy, steps, rng)
