"""Basis behaviours (a leg's actions): for every zone and action, the zone the leg moves to.

A :class:`Basis` is to actions what :class:`~hexapod_envs.zones.Discretization` is to zones.
``"cyclic"`` and ``"goto"`` are two definitions over a discretization (:data:`BASES`); a new basis
is one more ``Basis``, given as the ``basis`` option.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from hexapod_envs.zones import Discretization


@dataclass(frozen=True)
class Basis:
    """A leg's basis behaviours over the zones of a discretization (indices in cycle order).

    Args:
        name: what the basis is called (``"cyclic"``, ``"goto"``, or a name of your own).
        next_zone: ``next_zone[z][k]``, the zone that action ``k`` moves a leg in zone ``z`` to:
            a row per zone, the same number of actions in every row. In every zone some action
            must keep the leg where it is, since that is what a failed action does (``p_fail``).
            Any 2-D integer array-like; it is kept as a tuple of tuples.
    """

    name: str
    next_zone: tuple[tuple[int, ...], ...]

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise ValueError(f"basis: a basis needs a name (a non-empty str), got {self.name!r}")
        try:
            table = np.asarray(self.next_zone)
        except ValueError:  # ragged rows
            table = np.empty(0, dtype=object)
        if table.ndim != 2 or table.dtype.kind not in "iu" or table.shape[0] < 2:
            raise ValueError(
                f"basis {self.name!r}: next_zone must be a table of integers with a row per zone "
                f"(at least 2) and a column per action, got {self.next_zone!r}"
            )
        n_zones = table.shape[0]
        if table.size == 0 or table.min() < 0 or table.max() >= n_zones:
            raise ValueError(
                f"basis {self.name!r}: next_zone entries must be zone indices in [0, {n_zones}), "
                f"got {self.next_zone!r}"
            )
        stays = table == np.arange(n_zones)[:, None]
        if not stays.any(axis=1).all():
            zone = int(np.argmin(stays.any(axis=1)))
            raise ValueError(
                f"basis {self.name!r}: no action keeps a leg in zone {zone} (a failed action "
                "must stay, so every zone needs an action that stays)"
            )
        object.__setattr__(self, "next_zone", tuple(tuple(int(z) for z in row) for row in table))

    @property
    def n_zones(self) -> int:
        return len(self.next_zone)

    @property
    def n_actions(self) -> int:
        return len(self.next_zone[0])

    @cached_property
    def table(self) -> np.ndarray:
        """``[n_zones, n_actions]`` int64 (read-only): ``next_zone`` as an array."""
        table = np.array(self.next_zone, dtype=np.int64)
        table.flags.writeable = False
        return table

    @cached_property
    def stay_action(self) -> np.ndarray:
        """``[n_zones]`` int64 (read-only): per zone, the action that keeps a leg there (the
        lowest, if several); a failed action acts as this one."""
        stay = np.argmax(self.table == np.arange(self.n_zones)[:, None], axis=1).astype(np.int64)
        stay.flags.writeable = False
        return stay


def cyclic(discretization: Discretization) -> Basis:
    """Return the paper's two behaviours: ``0`` stays in the zone, ``1`` moves on to the next zone
    of the cycle."""
    zones = np.arange(discretization.n_zones)
    return Basis("cyclic", np.stack([zones, (zones + 1) % discretization.n_zones], axis=1))


def goto(discretization: Discretization) -> Basis:
    """Return one behaviour per zone: action ``k`` moves the leg straight to zone ``k``."""
    n = discretization.n_zones
    return Basis("goto", np.broadcast_to(np.arange(n), (n, n)))


BASES: dict[str, Callable[[Discretization], Basis]] = {"cyclic": cyclic, "goto": goto}
"""The named bases: name -> its definition over a discretization."""


def resolve(basis: str | Basis, discretization: Discretization) -> Basis:
    """Return the ``basis`` option (a name from :data:`BASES` or a :class:`Basis`) over
    ``discretization``; ValueError naming the option when it does not fit."""
    if isinstance(basis, Basis):
        if basis.n_zones != discretization.n_zones:
            raise ValueError(
                f"basis: {basis.name!r} is defined over {basis.n_zones} zones, but zones has "
                f"{discretization.n_zones} ({discretization.names!r})"
            )
        return basis
    if not isinstance(basis, str) or basis not in BASES:
        raise ValueError(f"basis: expected one of {tuple(BASES)} or a Basis, got {basis!r}")
    return BASES[basis](discretization)
