"""Which supports hold the body up: the centre of mass strictly inside the stance feet's hull.

A *support* gives every leg a foot code (``FOOT_AIRBORNE`` for a leg not in stance, ``FOOT_FRONT``,
``FOOT_BACK``). It holds iff the origin lies strictly inside the convex hull of its stance feet,
that is iff no closed half-plane bounded by a line through the origin holds them all. Such a line,
where one exists, can be turned about the origin until it meets a stance foot; so the directions
normal to the ``2 n_legs`` places a foot can stand are witnesses enough: a support holds iff no
witness ``u`` has ``u . p <= 0`` for each of its stance feet ``p``. A witness normal to a foot that
is not in the support is still a true separating direction, so testing all of them is exact.

Each witness is one bit of a mask; a leg's foot code selects the witnesses its foot does not rule
out; a support holds iff the AND of its legs' masks is zero (fewer than three stance feet never
hold). The masks of each group of legs are tabulated over the group's codes, so a batch costs one
mixed-radix encoding and one gather per group.
"""

from __future__ import annotations

import numpy as np

from hexapod_envs.morphology import STROKE
from hexapod_envs.zones import FOOT_BACK, FOOT_FRONT

GROUP_LEGS = 12
"""Legs per tabulated group: a group's table has ``3 ** legs`` entries, built as uint64 masks
(4.25 MB for 12 legs); a robot of one group keeps only its bool table (0.5 MB for 12), a robot of
several groups keeps every group's masks."""
ON_THE_LINE = 1e-9
"""Feet within this distance (body units) of a witness line count as on it (not inside)."""


class SupportPolygon:
    """The stability test of the supports of legs mounted at ``mounts [n_legs, 2]``.

    ``holds(codes)`` tests a batch of supports. With one group (``n_legs <= group_legs``) it is one
    gather from ``table``, the ``[3 ** n_legs]`` bool table of every support (entry
    ``sum(code[j] * 3 ** j)``), and only that table is kept; with more legs ``table`` is None and
    the groups' masks are ANDed per call, in memory that grows as ``3 ** group_legs`` rather than
    ``3 ** n_legs``.
    """

    def __init__(self, mounts: np.ndarray, group_legs: int = GROUP_LEGS) -> None:
        n_legs = len(mounts)
        masks = _foot_masks(mounts)  # [L, 3]
        groups = np.array_split(np.arange(n_legs), -(-n_legs // group_legs))
        weights = np.zeros((n_legs, len(groups)), dtype=np.int64)
        for g, legs in enumerate(groups):
            weights[legs, g] = 3 ** np.arange(len(legs))
        self._weights = weights
        tables = [_group_table(masks[legs]) for legs in groups]  # [3 ** k] uint64 each
        self.table = tables[0] == 0 if len(groups) == 1 else None
        self._tables = [] if len(groups) == 1 else tables  # the masks, where holds ANDs them

    def holds(self, codes: np.ndarray) -> np.ndarray:
        """Return ``[...]`` bool: does each support of foot codes ``codes [..., n_legs]`` hold?"""
        index = np.asarray(codes) @ self._weights
        if self.table is not None:
            return self.table[index[..., 0]]
        mask = self._tables[0][index[..., 0]]
        for g in range(1, len(self._tables)):
            mask = mask & self._tables[g][index[..., g]]
        return mask == 0

    @property
    def nbytes(self) -> int:
        """Bytes of the tables kept: ``table``, or the groups' masks."""
        if self.table is not None:
            return self.table.nbytes
        return sum(t.nbytes for t in self._tables)


def _foot_masks(mounts: np.ndarray) -> np.ndarray:
    """``[n_legs, 3]`` uint64: per leg and foot code, the witnesses (one bit each) that the foot
    leaves standing: all of them for an airborne leg, else those with the foot on or behind their
    line."""
    x = mounts[:, :1] + np.array([[STROKE / 2, -STROKE / 2]])  # [L, 2]: front, back
    feet = np.stack([x, np.broadcast_to(mounts[:, 1:], x.shape)], axis=-1).reshape(-1, 2)
    normals = np.stack([-feet[:, 1], feet[:, 0]], axis=1)
    witnesses = np.unique(np.round(np.concatenate([normals, -normals]), 12), axis=0)  # [C, 2]
    if len(witnesses) > 64:
        raise ValueError(f"stability: {len(mounts)} legs need {len(witnesses)} witnesses, past 64")
    behind = (feet @ witnesses.T <= ON_THE_LINE).reshape(len(mounts), 2, -1)  # [L, foot, C]
    standing = np.ones((len(mounts), 3, len(witnesses)), dtype=bool)
    standing[:, FOOT_FRONT], standing[:, FOOT_BACK] = behind[:, 0], behind[:, 1]
    bits = np.uint64(1) << np.arange(len(witnesses), dtype=np.uint64)
    return np.bitwise_or.reduce(np.where(standing, bits, np.uint64(0)), axis=-1)


def _group_table(masks: np.ndarray) -> np.ndarray:
    """``[3 ** k]``: the AND of the masks ``[k, 3]`` of every code of ``k`` legs (code
    ``sum(code[j] * 3 ** j)``), built one leg at a time (no ``[3 ** k, k]`` intermediate)."""
    table = masks[0]
    for leg_masks in masks[1:]:
        table = (leg_masks[:, None] & table[None]).ravel()
    return table
