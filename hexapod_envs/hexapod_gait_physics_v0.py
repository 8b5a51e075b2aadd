"""``HexapodGaitPhysics``: every option open, with the defaults of
:class:`~hexapod_envs.physics.envs.PhysicsParallelEnv` (the MuJoCo body)."""

from __future__ import annotations

from typing import Any

from pettingzoo import AECEnv
from pettingzoo.utils import parallel_to_aec

from hexapod_envs.parallel import make_preset
from hexapod_envs.physics.envs import PhysicsParallelEnv


def parallel_env(**kwargs: Any) -> PhysicsParallelEnv:
    """Make the ``HexapodGait`` preset as a PettingZoo parallel env.

    Keyword arguments (:class:`~hexapod_envs.physics.envs.PhysicsParallelEnv`'s)
    override the preset's options.
    """
    return make_preset("HexapodGait", __name__, PhysicsParallelEnv, **kwargs)


def env(**kwargs: Any) -> AECEnv:
    """Make the AEC twin of :func:`parallel_env` (through ``parallel_to_aec``)."""
    return parallel_to_aec(parallel_env(**kwargs))
