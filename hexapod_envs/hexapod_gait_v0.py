"""``HexapodGait``: every option open, with the defaults of :class:`HexapodParallelEnv`."""

from __future__ import annotations

from typing import Any

from pettingzoo import AECEnv
from pettingzoo.utils import parallel_to_aec

from hexapod_envs.parallel import HexapodParallelEnv, make_preset


def parallel_env(**kwargs: Any) -> HexapodParallelEnv:
    """Make the ``HexapodGait`` preset as a PettingZoo parallel env.

    Keyword arguments (:class:`~hexapod_envs.parallel.HexapodParallelEnv`'s)
    override the preset's options.
    """
    return make_preset("HexapodGait", __name__, **kwargs)


def env(**kwargs: Any) -> AECEnv:
    """Make the AEC twin of :func:`parallel_env` (through ``parallel_to_aec``)."""
    return parallel_to_aec(parallel_env(**kwargs))
