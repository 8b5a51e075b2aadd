"""The robot's body: leg names, mount points, roles and mirror pairs."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

STROKE = 0.8
"""Stroke length in body units: a foot in front stands at ``x_mount + STROKE / 2``."""

ROLES = ("front", "centre", "rear")


@dataclass(frozen=True)
class Morphology:
    """``n_pairs`` leg pairs; legs ``L1..Ln`` then ``R1..Rn``, numbered from the front."""

    n_pairs: int

    @property
    def n_legs(self) -> int:
        return 2 * self.n_pairs

    @cached_property
    def names(self) -> tuple[str, ...]:
        """Agent order: ``L1..Ln, R1..Rn``."""
        return tuple(f"{side}{k}" for side in "LR" for k in range(1, self.n_pairs + 1))

    @cached_property
    def side(self) -> np.ndarray:
        """``[n_legs]``: 0 for left legs, 1 for right legs."""
        return np.repeat([0, 1], self.n_pairs)

    @cached_property
    def rank(self) -> np.ndarray:
        """``[n_legs]``: 0-based position from the front."""
        return np.tile(np.arange(self.n_pairs), 2)

    @cached_property
    def alternating_groups(self) -> np.ndarray:
        """``[n_legs]`` 0 or 1: the two alternating leg groups (``{L1, R2, L3}`` is group 0)."""
        return (self.rank + self.side) % 2

    @cached_property
    def mounts(self) -> np.ndarray:
        """``[n_legs, 2]`` mount points ``(x, y)``: x front-positive, y +1 left, -1 right."""
        x = (self.n_pairs + 1) / 2 - (self.rank + 1)
        y = np.where(self.side == 0, 1.0, -1.0)
        return np.stack([x, y], axis=1)

    @cached_property
    def mirror(self) -> np.ndarray:
        """``[n_legs]``: the index of each leg's contralateral partner (``L2 <-> R2``)."""
        return (np.arange(self.n_legs) + self.n_pairs) % self.n_legs

    @cached_property
    def roles(self) -> dict[str, str]:
        """Leg name -> ``"front"``, ``"centre"`` or ``"rear"`` (the paper's Q_f, Q_c, Q_r)."""
        role = {0: "front", self.n_pairs - 1: "rear"}
        return {
            name: role.get(int(r), "centre") for name, r in zip(self.names, self.rank, strict=True)
        }

    @cached_property
    def mirror_pairs(self) -> tuple[tuple[str, str], ...]:
        return tuple((f"L{k}", f"R{k}") for k in range(1, self.n_pairs + 1))

    def leg_index(self, name: str, option: str) -> int:
        if name not in self.names:
            raise ValueError(f"{option}: unknown leg {name!r}; legs are {', '.join(self.names)}")
        return self.names.index(name)
