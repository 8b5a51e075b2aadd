"""Zone discretizations of a leg's output space (the paper's Figure 2).

A discretization is an ordered cycle of zones. Each zone is airborne or on the ground, and a
ground zone puts the foot at the front or at the back of its stroke. Zone indices follow the cycle
order, so that the cyclic basis behaviour "advance" is ``(z + 1) % n_zones``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hexapod_envs.morphology import Morphology

FOOT_AIRBORNE, FOOT_FRONT, FOOT_BACK = 0, 1, 2
"""Foot codes: where a zone puts the foot (used by the stability table)."""

_FOOT_CODES = {None: FOOT_AIRBORNE, "front": FOOT_FRONT, "back": FOOT_BACK}


@dataclass(frozen=True)
class Discretization:
    """An ordered cycle of zones.

    Args:
        names: one letter per zone, in cycle order (``"ABC"``).
        feet: per zone, ``None`` for an airborne zone, ``"front"`` or ``"back"`` for a ground zone.
    """

    names: str
    feet: tuple[str | None, ...]

    def __post_init__(self) -> None:
        if len(self.names) < 2:
            raise ValueError(f"zones: a discretization needs at least 2 zones, got {self.names!r}")
        if len(set(self.names)) != len(self.names) or not all(c.isalpha() for c in self.names):
            raise ValueError(f"zones: zone names must be distinct letters, got {self.names!r}")
        if len(self.feet) != len(self.names):
            raise ValueError(
                f"zones: {len(self.names)} names but {len(self.feet)} foot positions "
                f"({self.feet!r})"
            )
        bad = [f for f in self.feet if f not in _FOOT_CODES]
        if bad:
            raise ValueError(f"zones: foot positions must be None, 'front' or 'back', got {bad!r}")

    @property
    def n_zones(self) -> int:
        return len(self.names)

    @property
    def foot_code(self) -> np.ndarray:
        """``[n_zones]`` int8: FOOT_AIRBORNE, FOOT_FRONT or FOOT_BACK per zone."""
        return np.array([_FOOT_CODES[f] for f in self.feet], dtype=np.int8)

    @property
    def ground(self) -> np.ndarray:
        """``[n_zones]`` bool: the zone is on the ground."""
        return self.foot_code != FOOT_AIRBORNE

    @property
    def first_airborne(self) -> int | None:
        """Index of the first airborne zone (where a ``"lifted"`` fault holds a leg), if any."""
        airborne = np.flatnonzero(~self.ground)
        return int(airborne[0]) if airborne.size else None

    def index(self, letter: str) -> int:
        """Return the zone index of a zone letter."""
        return self.names.index(letter)

    def parse(self, text: str, n_legs: int, option: str = "init") -> np.ndarray:
        """Return a zone string in agent order (``"BCBCBC"``) as an ``[n_legs]`` array of zone
        indices."""
        if len(text) != n_legs or any(c not in self.names for c in text):
            raise ValueError(
                f"{option}: expected {n_legs} zone letters from {self.names!r} "
                f"(or 'random'), got {text!r}"
            )
        return np.array([self.names.index(c) for c in text], dtype=np.int64)

    def format(self, zones: np.ndarray) -> str:
        """Zone indices as a zone string."""
        return "".join(self.names[int(z)] for z in zones)


class AlternatingStart(str):
    """A start that alternates two zones over the legs, as the paper's ``BCBCBC``: each leg is in
    the other zone from its neighbours on its side and from its contralateral partner. It is the
    zone string (agent order) for ``n_pairs`` leg pairs, and :class:`HexapodConfig` makes it again
    for the config's own ``n_pairs``: a preset's start follows ``n_pairs``, while a zone string a
    user gives is taken as it is.

    Args:
        first: the zone of ``L1`` (a zone letter).
        second: the other zone.
        n_pairs: the leg pairs of the robot the string is for.
    """

    first: str
    second: str

    def __new__(cls, first: str, second: str, n_pairs: int = 3) -> AlternatingStart:
        groups = Morphology(n_pairs).alternating_groups
        start = super().__new__(cls, "".join((first, second)[group] for group in groups))
        start.first, start.second = first, second
        return start

    def __getnewargs__(self) -> tuple[str, str, int]:  # copies and pickles keep the pattern
        return self.first, self.second, len(self) // 2

    def for_pairs(self, n_pairs: int) -> AlternatingStart:
        """Return the same pattern over ``n_pairs`` leg pairs."""
        return AlternatingStart(self.first, self.second, n_pairs)


THREE_ZONES = Discretization("ABC", (None, "front", "back"))
"""Figure 2 right: A lifted, B on the ground in front, C on the ground behind."""

FOUR_ZONES = Discretization("ABDC", (None, None, "front", "back"))
"""Figure 2 left: A lifted behind, B lifted in front, D on the ground in front, C behind."""

DISCRETIZATIONS = {3: THREE_ZONES, 4: FOUR_ZONES}
