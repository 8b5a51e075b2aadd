"""Zone postures over discretizations of any shape, and the zone measured from joint angles."""

import numpy as np
import pytest

from hexapod_envs.physics import PhysicsParams
from hexapod_envs.physics.postures import LIFT, SWING, Postures, swing_front, zone_postures
from hexapod_envs.zones import THREE_ZONES, Discretization

PARAMS = PhysicsParams()
FRONT = swing_front(PARAMS)


def expected_swing(feet: tuple) -> list[float]:
    """Each zone's swing by walking the cycle: a ground zone's own, an airborne zone's spread
    evenly over its run from the ground zone before to the one after (a lone one midway), and
    mid swing when no zone is on the ground."""
    n = len(feet)
    own = {"front": FRONT, "back": -FRONT, None: 0.0}
    if all(f is None for f in feet):
        return [0.0] * n
    swings = []
    for z in range(n):
        if feet[z] is not None:
            swings.append(own[feet[z]])
            continue
        back = next(k for k in range(1, n + 1) if feet[(z - k) % n] is not None)
        ahead = next(k for k in range(1, n + 1) if feet[(z + k) % n] is not None)
        run = back + ahead - 1
        fraction = 0.5 if run == 1 else (back - 1) / (run - 1)
        start, end = own[feet[(z - back) % n]], own[feet[(z + ahead) % n]]
        swings.append((1 - fraction) * start + fraction * end)
    return swings


@pytest.mark.parametrize(
    "feet",
    [
        (None, None),
        (None, None, None),
        ("front", None, None),
        (None, "back", None, None),
        ("back", None, None, None, "front"),
        (None, "front", None, "back", None, None),
        (None, None, "front", None, None, None, "back"),
    ],
)
def test_airborne_zones_spread_between_the_ground_zones_around_them(feet):
    table = zone_postures(Discretization("ABCDEFG"[: len(feet)], feet), PARAMS)
    np.testing.assert_allclose(table[:, SWING], expected_swing(feet), atol=1e-12)
    lifted = [PARAMS.lift_angle if f is None else 0.0 for f in feet]
    np.testing.assert_array_equal(table[:, LIFT], lifted)


def test_an_exact_tie_goes_to_the_intended_zone_and_only_a_tie():
    """Midway between ``B`` (front) and ``C`` (back) on the ground, either is measured as the
    intended one; at ``C``'s own posture, ``C`` whatever was intended."""
    postures = Postures(THREE_ZONES, PARAMS)
    midway = np.array([[0.0, 0.0], [0.0, 0.0]])
    assert postures.measure(midway, np.array([1, 2])).tolist() == [1, 2]
    at_c = np.broadcast_to(postures.table[2], (3, 2))
    assert postures.measure(at_c, np.array([0, 1, 2])).tolist() == [2, 2, 2]


def test_the_measured_zone_is_the_nearest_in_units_of_each_hinges_scale():
    """Random joint angles: the nearest zone with the swing in units of ``swing_front`` and the
    lift in units of ``lift_angle`` (the two scales differ, so unscaled distances disagree),
    whichever zone was intended (no exact tie)."""
    postures = Postures(THREE_ZONES, PARAMS)
    scale = np.array([FRONT, PARAMS.lift_angle])
    angles = np.random.default_rng(0).uniform(-1.5, 1.5, size=(2000, 2)) * scale
    nearest = [
        int(np.argmin([np.sum(((a - p) / scale) ** 2) for p in postures.table])) for a in angles
    ]
    intended = np.random.default_rng(1).integers(0, 3, len(angles))
    measured = postures.measure(angles, intended)
    assert measured.tolist() == nearest
    unscaled = np.argmin(((angles[:, None] - postures.table) ** 2).sum(axis=-1), axis=1)
    assert (unscaled != measured).any()
