"""Discretizations and alternating starts: what each is made of, and every bad one refused."""

import copy
import pickle

import numpy as np
import pytest

from hexapod_envs.zones import (
    FOOT_AIRBORNE,
    FOOT_BACK,
    FOOT_FRONT,
    FOUR_ZONES,
    THREE_ZONES,
    AlternatingStart,
    Discretization,
)


def test_the_papers_discretizations_put_the_feet_as_figure_2():
    assert THREE_ZONES.foot_code.tolist() == [FOOT_AIRBORNE, FOOT_FRONT, FOOT_BACK]
    assert FOUR_ZONES.foot_code.tolist() == [FOOT_AIRBORNE, FOOT_AIRBORNE, FOOT_FRONT, FOOT_BACK]
    assert THREE_ZONES.ground.tolist() == [False, True, True]
    assert (THREE_ZONES.first_airborne, FOUR_ZONES.first_airborne) == (0, 0)
    assert Discretization("PQR", ("front", None, "back")).first_airborne == 1
    assert Discretization("AB", ("front", "back")).first_airborne is None
    assert [FOUR_ZONES.index(c) for c in "ABDC"] == [0, 1, 2, 3]


def test_a_zone_string_parses_and_formats_back():
    zones = FOUR_ZONES.parse("ABDCCA", 6)
    assert zones.dtype == np.int64 and zones.tolist() == [0, 1, 2, 3, 3, 0]
    assert FOUR_ZONES.format(zones) == "ABDCCA"
    with pytest.raises(ValueError, match=r"^start: expected 6 zone letters from 'ABC'"):
        THREE_ZONES.parse("BCBCBD", 6, option="start")


@pytest.mark.parametrize(
    ("names", "feet", "message"),
    [
        ("A", (None,), "at least 2 zones"),
        ("AA", (None, "front"), "distinct letters"),
        ("A1", (None, "front"), "distinct letters"),
        ("ABC", (None, "front"), "3 names but 2 foot positions"),
        ("AB", (None, "middle"), r"got \['middle'\]"),
    ],
)
def test_a_bad_discretization_is_refused_saying_why(names, feet, message):
    with pytest.raises(ValueError, match=f"^zones: .*{message}"):
        Discretization(names, feet)


def test_the_smallest_discretization_has_two_zones():
    assert Discretization("AB", (None, "back")).n_zones == 2


@pytest.mark.parametrize(("n_pairs", "text"), [(2, "BCCB"), (3, "BCBCBC"), (4, "BCBCCBCB")])
def test_an_alternating_start_follows_the_pairs_and_survives_copies(n_pairs, text):
    start = AlternatingStart("C", "B").for_pairs(3).for_pairs(n_pairs)
    assert AlternatingStart("B", "C", n_pairs) == text
    assert start == text.translate(str.maketrans("BC", "CB"))
    for twin in (copy.deepcopy(start), pickle.loads(pickle.dumps(start))):
        assert twin == start and (twin.first, twin.second) == ("C", "B")
        assert twin.for_pairs(3) == "CBCBCB"
