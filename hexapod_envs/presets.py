"""The registered presets: the paper's two settings and the open one."""

from __future__ import annotations

from collections.abc import Collection
from dataclasses import dataclass, field
from typing import Any

from hexapod_envs.zones import AlternatingStart


@dataclass(frozen=True)
class Preset:
    """A named setting: the env options it sets (``kwargs``; an :class:`AlternatingStart` start
    follows ``n_pairs``) and its episode length."""

    name: str
    kwargs: dict[str, Any] = field(default_factory=dict)
    max_cycles: int = 100
    """Episode length: ``max_cycles`` (PettingZoo) and ``max_episode_steps`` (Gymnasium)."""

    def options(self, drop: Collection[str] = ()) -> dict[str, Any]:
        """Return the preset's env options, less those named in ``drop`` (the options of the
        discrete faces only, :data:`DISCRETE_ONLY`, on a face that refuses them)."""
        return {name: value for name, value in self.kwargs.items() if name not in drop}


PRESETS = {
    "Kafka": Preset(
        "Kafka",
        {"zones": 3, "coupling": "full", "basis": "cyclic", "init": AlternatingStart("B", "C")},
        max_cycles=10,
    ),
    "Cruse": Preset(
        "Cruse",
        {"zones": 4, "coupling": "sparse", "basis": "cyclic", "init": "random"},
        max_cycles=100,
    ),
    "HexapodGait": Preset("HexapodGait", {}, max_cycles=100),
}

DISCRETE_ONLY = {
    "basis": "a leg's action is its joints' servo targets, not a basis behaviour",
    "obs_type": "a leg observes joint angles and the torso, not zones",
    "p_fail": "no basis behaviour is there to fail; the legs fail physically",
    "faults": "a fault is a basis behaviour's, and no basis behaviour is there",
}
"""The options of the discrete faces only (what a leg's zone actions and observations mean) ->
why the continuous face of the body refuses them; its presets leave them out."""
