"""``KafkaPhysicsContinuous``: the ``Kafka`` preset's robot (3 zones, full coupling,
``init="BCBCBC"``, 10 steps per episode) on the continuous face of the MuJoCo body
(:class:`~hexapod_envs.physics.continuous.PhysicsContinuousParallelEnv`: each leg sets its joints'
servo targets; the preset's ``basis`` means nothing there and is left out)."""

from __future__ import annotations

from typing import Any

from pettingzoo import AECEnv
from pettingzoo.utils import parallel_to_aec

from hexapod_envs.parallel import make_preset
from hexapod_envs.physics.continuous import PhysicsContinuousParallelEnv
from hexapod_envs.presets import DISCRETE_ONLY


def parallel_env(**kwargs: Any) -> PhysicsContinuousParallelEnv:
    """Make the ``Kafka`` preset's robot on the continuous face as a PettingZoo parallel env.

    Keyword arguments (:class:`~hexapod_envs.physics.continuous.PhysicsContinuousParallelEnv`'s)
    override the preset's options; its discrete-only ones are left out.
    """
    return make_preset(
        "Kafka", __name__, PhysicsContinuousParallelEnv, drop=DISCRETE_ONLY, **kwargs
    )


def env(**kwargs: Any) -> AECEnv:
    """Make the AEC twin of :func:`parallel_env` (through ``parallel_to_aec``)."""
    return parallel_to_aec(parallel_env(**kwargs))
