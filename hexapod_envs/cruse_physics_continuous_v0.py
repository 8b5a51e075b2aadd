"""``CrusePhysicsContinuous``: the ``Cruse`` preset's robot (its zones, coupling, start and episode
length) on the continuous face of the MuJoCo body
(:class:`~hexapod_envs.physics.continuous.PhysicsContinuousParallelEnv`: each leg sets its joints'
servo targets; the preset's discrete-only options, such as ``basis``, mean nothing there and are
left out)."""

from __future__ import annotations

from typing import Any

from pettingzoo import AECEnv
from pettingzoo.utils import parallel_to_aec

from hexapod_envs.parallel import make_preset
from hexapod_envs.physics.continuous import PhysicsContinuousParallelEnv
from hexapod_envs.presets import DISCRETE_ONLY


def parallel_env(**kwargs: Any) -> PhysicsContinuousParallelEnv:
    """Make the ``Cruse`` preset's robot on the continuous face as a PettingZoo parallel env.

    Keyword arguments (:class:`~hexapod_envs.physics.continuous.PhysicsContinuousParallelEnv`'s)
    override the preset's options; its discrete-only ones are left out.
    """
    return make_preset(
        "Cruse", __name__, PhysicsContinuousParallelEnv, drop=DISCRETE_ONLY, **kwargs
    )


def env(**kwargs: Any) -> AECEnv:
    """Make the AEC twin of :func:`parallel_env` (through ``parallel_to_aec``)."""
    return parallel_to_aec(parallel_env(**kwargs))
