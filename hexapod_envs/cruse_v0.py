"""``Cruse``: the paper's cellular-automaton / GA setting (4 zones, sparse coupling, cyclic basis,
``init="random"``)."""

from __future__ import annotations

from typing import Any

from pettingzoo import AECEnv
from pettingzoo.utils import parallel_to_aec

from hexapod_envs.parallel import HexapodParallelEnv, make_preset


def parallel_env(**kwargs: Any) -> HexapodParallelEnv:
    """Make the ``Cruse`` preset as a PettingZoo parallel env.

    Keyword arguments (:class:`~hexapod_envs.parallel.HexapodParallelEnv`'s)
    override the preset's options.
    """
    return make_preset("Cruse", __name__, **kwargs)


def env(**kwargs: Any) -> AECEnv:
    """Make the AEC twin of :func:`parallel_env` (through ``parallel_to_aec``)."""
    return parallel_to_aec(parallel_env(**kwargs))
