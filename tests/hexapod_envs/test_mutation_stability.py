"""The support test on legs mounted anywhere, against an independent reference: the origin is
strictly inside the convex hull of points iff no angular gap between them, seen from the origin,
reaches half a turn."""

import itertools

import numpy as np
import pytest

from hexapod_envs.morphology import STROKE
from hexapod_envs.stability import SupportPolygon
from hexapod_envs.zones import FOOT_AIRBORNE, FOOT_BACK, FOOT_FRONT


def strictly_inside(points: np.ndarray) -> bool:
    """Whether the origin lies strictly inside the convex hull of ``points [k, 2]``."""
    if len(points) < 3:
        return False
    angles = np.sort(np.arctan2(points[:, 1], points[:, 0]))
    gaps = np.diff(np.concatenate([angles, angles[:1] + 2 * np.pi]))
    return bool(gaps.max() < np.pi)


def reference(mounts: np.ndarray, codes: np.ndarray) -> np.ndarray:
    """``[n]`` the reference answer for each support ``codes [n, n_legs]``."""
    offset = {FOOT_FRONT: STROKE / 2, FOOT_BACK: -STROKE / 2}
    return np.array(
        [
            strictly_inside(
                np.array(
                    [
                        mounts[leg] + [offset[code], 0.0]
                        for leg, code in enumerate(support)
                        if code != FOOT_AIRBORNE
                    ]
                ).reshape(-1, 2)
            )
            for support in codes
        ]
    )


def around(n_legs: int, rng: np.random.Generator) -> np.ndarray:
    """``[n_legs, 2]`` mounts at random distances and jittered angles around the origin."""
    angles = 2 * np.pi * (np.arange(n_legs) + rng.uniform(-0.4, 0.4, n_legs)) / n_legs
    return rng.uniform(0.3, 1.5, (n_legs, 1)) * np.stack([np.cos(angles), np.sin(angles)], axis=1)


@pytest.mark.parametrize(("n_legs", "group_legs"), [(4, 12), (5, 12), (5, 2)])
def test_every_support_of_asymmetric_legs_matches_the_hull(n_legs, group_legs):
    """Legs at random places (no mirror symmetry): every support, in one table or in groups."""
    mounts = around(n_legs, np.random.default_rng(n_legs))
    codes = np.array(list(itertools.product(range(3), repeat=n_legs)))
    expected = reference(mounts, codes)
    assert expected.any() and not expected.all()
    np.testing.assert_array_equal(SupportPolygon(mounts, group_legs).holds(codes), expected)


def test_sixty_four_witnesses_fit_and_more_are_refused():
    """Sixteen legs at generic places make 32 feet, 64 witness directions (two per foot): the
    most a mask holds, every bit deciding; a seventeenth leg is refused, naming the count."""
    rng = np.random.default_rng(16)
    mounts = around(17, rng)
    codes = rng.integers(0, 3, size=(3000, 16))
    codes[:, rng.permutation(16)[:4]] = FOOT_AIRBORNE  # gaps, so that some supports fail
    expected = reference(mounts[:16], codes)
    assert expected.any() and not expected.all()
    polygon = SupportPolygon(mounts[:16], group_legs=4)
    np.testing.assert_array_equal(polygon.holds(codes), expected)
    with pytest.raises(ValueError, match=r"^stability: 17 legs need 68 witnesses, past 64$"):
        SupportPolygon(mounts)


def test_legs_at_the_same_place_share_their_witnesses():
    """Seventeen legs, two of them at one place: 33 distinct feet would need 66 witnesses, but
    the twin's feet add none, so 64 suffice and the supports are still the hull's."""
    rng = np.random.default_rng(16)
    mounts = around(17, rng)[:16]
    twins = np.concatenate([mounts, mounts[:1]])
    codes = rng.integers(0, 3, size=(500, 17))
    codes[:, rng.permutation(17)[:4]] = FOOT_AIRBORNE
    np.testing.assert_array_equal(
        SupportPolygon(twins, group_legs=6).holds(codes), reference(twins, codes)
    )
