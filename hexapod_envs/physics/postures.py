"""Zones as postures of a leg's two hinges, the phased servo targets between them, and the zone
measured from joint angles.

A posture is ``(swing, lift)`` in radians. Positive swing moves the foot forward, positive lift
raises it; both hinges are mirrored on the right side, so one posture means the same on every leg.
A ground zone stands with lift 0 and its foot at the front (``+swing_front``) or the back
(``-swing_front``) of its stroke; ``swing_front`` puts the foot exactly where the kinematic model
does, half a stroke ahead of its mount. An airborne zone is lifted by ``lift_angle``, its swing
between the ground zones around it in the cycle: a lone airborne zone at mid swing (3 zones:
``A``), a run of several spread evenly from the one before to the one after (4 zones: ``A`` behind,
``B`` in front).
"""

from __future__ import annotations

import math

import numpy as np

from hexapod_envs.morphology import STROKE
from hexapod_envs.physics.params import PhysicsParams
from hexapod_envs.zones import FOOT_BACK, FOOT_FRONT, Discretization

SWING, LIFT = 0, 1
"""Column of each hinge in a posture (and in a leg's joint angles)."""


def swing_front(params: PhysicsParams) -> float:
    """Return the swing angle that puts a foot half a stroke ahead of its mount."""
    return math.asin(STROKE / 2 * params.body_unit / params.leg_reach)


def zone_postures(discretization: Discretization, params: PhysicsParams) -> np.ndarray:
    """Return ``[n_zones, 2]``: each zone's ``(swing, lift)``."""
    front = swing_front(params)
    foot = discretization.foot_code
    ground_swing = np.where(foot == FOOT_FRONT, front, np.where(foot == FOOT_BACK, -front, 0.0))
    n = discretization.n_zones
    ground = np.flatnonzero(discretization.ground)
    postures = np.zeros((n, 2))
    postures[:, SWING] = ground_swing
    for z in np.flatnonzero(~discretization.ground):
        postures[z, LIFT] = params.lift_angle
        if ground.size == 0:
            continue  # no ground zone: every airborne zone at mid swing
        before = ground[(ground < z).nonzero()[0][-1]] if (ground < z).any() else ground[-1]
        after = ground[(ground > z).nonzero()[0][0]] if (ground > z).any() else ground[0]
        run = (after - before - 1) % n  # airborne zones from `before` to `after`
        rank = (z - before - 1) % n
        fraction = 0.5 if run == 1 else rank / (run - 1)
        postures[z, SWING] = (1 - fraction) * ground_swing[before] + fraction * ground_swing[after]
    return postures


class Postures:
    """The postures of one discretization and what a decision step does with them.

    Attributes:
        table: ``[n_zones, 2]`` the zones' postures.
        phased: ``[n_zones, n_zones, 2, 2]``: for a leg going from zone ``z`` to ``z'``, the servo
            targets of the first part of the decision step (``phased[z, z', 0]``) and of the rest
            (``phased[z, z', 1]``, always the target posture). A leg that leaves the ground first
            lifts (swing held), one that lands first swings (lift held); every other move goes
            straight to its target.
        scale: ``[2]`` the angle that counts as one unit of distance per hinge when a leg's zone
            is measured (the swing from mid to front, the lift of an airborne zone).
        stroke_metres: a foot's travel relative to the body from the front ground posture to the
            back one (the kinematic model's stroke, in metres).
    """

    def __init__(self, discretization: Discretization, params: PhysicsParams) -> None:
        self.table = zone_postures(discretization, params)
        ground = discretization.ground
        n = discretization.n_zones
        start = np.broadcast_to(self.table[:, None, :], (n, n, 2))
        target = np.broadcast_to(self.table[None, :, :], (n, n, 2))
        first = target.copy()
        leaves = ground[:, None] & ~ground[None, :]
        lands = ~ground[:, None] & ground[None, :]
        first[leaves, SWING] = start[leaves, SWING]
        first[lands, LIFT] = start[lands, LIFT]
        self.phased = np.stack([first, target], axis=2)
        self.scale = np.array([swing_front(params), params.lift_angle])
        self.stroke_metres = 2 * params.leg_reach * math.sin(swing_front(params))

    def targets(self, zones: np.ndarray, next_zones: np.ndarray) -> np.ndarray:
        """Return ``[..., 2 phases, 2 hinges]``: the servo targets of legs going from ``zones`` to
        ``next_zones``."""
        return self.phased[zones, next_zones]

    def measure(self, angles: np.ndarray, intended: np.ndarray) -> np.ndarray:
        """Return ``[...]`` the zone whose posture is nearest each leg's ``angles [..., 2]`` (each
        hinge in units of ``scale``); an exact tie goes to the ``intended`` zone, then the lowest.
        """
        gap = (angles[..., None, :] - self.table) / self.scale  # [..., Z, 2]
        distance = np.einsum("...zk,...zk->...z", gap, gap)
        n = self.table.shape[0]
        distance -= 1e-12 * (np.arange(n) == intended[..., None])
        return distance.argmin(axis=-1)
