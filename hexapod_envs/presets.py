"""The registered presets (DESIGN 3.5): the paper's two settings and the open one."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any


@dataclass(frozen=True)
class Preset:
    name: str
    kwargs: dict[str, Any] = field(default_factory=dict)
    max_cycles: int = 100
    """Episode length: ``max_cycles`` (PettingZoo) and ``max_episode_steps`` (Gymnasium)."""


PRESETS = {
    "Kafka": Preset(
        "Kafka",
        {"zones": 3, "coupling": "full", "basis": "cyclic", "init": "BCBCBC"},
        max_cycles=10,
    ),
    "Cruse": Preset(
        "Cruse",
        {"zones": 4, "coupling": "sparse", "basis": "cyclic", "init": "random"},
        max_cycles=100,
    ),
    "HexapodGait": Preset("HexapodGait", {}, max_cycles=100),
}
