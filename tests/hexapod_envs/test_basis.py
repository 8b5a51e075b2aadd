"""The basis behaviours as objects: the definitions, custom bases, bad ones, and the compiled and
per-leg steps agreeing for every basis, with action failures, over whole tables."""

from __future__ import annotations

import numpy as np
import pytest

from hexapod_envs import Basis, Discretization, HexapodConfig, HexapodModel
from hexapod_envs.basis import BASES, cyclic, goto
from hexapod_envs.parallel import HexapodParallelEnv
from hexapod_envs.simulator import RobotBatch
from hexapod_envs.zones import FOUR_ZONES, THREE_ZONES

FRONT_BACK = Discretization("AB", ("front", "back"))
SKIP = Basis("skip", [[0, 1, 2, 3, 0][k : k + 3] for k in range(3)] + [[3, 0, 1]])
"""On 4 zones: 0 stays, 1 moves on one zone, 2 moves on two (4 zones, 3 actions)."""
BACKWARDS = Basis("backwards", [[2, 0], [0, 1], [1, 2]])
"""On 3 zones: 0 steps back one zone, 1 stays (the stay action is not 0)."""

VARIANTS = {
    "cyclic": {},
    "goto": {"basis": "goto"},
    "cyclic-AB": {"zones": FRONT_BACK},
    "goto-AB": {"zones": FRONT_BACK, "basis": "goto"},
    "skip": {"zones": 4, "basis": SKIP, "n_pairs": 2, "faults": {"R1": "lifted"}},
    "backwards": {"basis": BACKWARDS, "faults": {"L2": "stuck"}},
    "goto-4zones": {"zones": 4, "basis": "goto", "n_pairs": 2},
}


def test_the_named_bases():
    assert set(BASES) == {"cyclic", "goto"}
    basis = cyclic(FOUR_ZONES)
    assert (basis.name, basis.n_zones, basis.n_actions) == ("cyclic", 4, 2)
    assert basis.table.tolist() == [[0, 1], [1, 2], [2, 3], [3, 0]]
    assert basis.stay_action.tolist() == [0, 0, 0, 0]
    basis = goto(THREE_ZONES)
    assert (basis.name, basis.n_actions) == ("goto", 3)
    assert basis.table.tolist() == [[0, 1, 2]] * 3
    assert basis.stay_action.tolist() == [0, 1, 2]
    assert BACKWARDS.stay_action.tolist() == [1, 1, 1]
    with pytest.raises(ValueError, match="read-only"):
        basis.table[0, 0] = 1


@pytest.mark.parametrize("options", VARIANTS.values(), ids=VARIANTS.keys())
def test_the_model_takes_its_actions_from_the_basis(options):
    model = HexapodModel(HexapodConfig(**options))
    basis = model.config.behaviours
    assert model.behaviours == basis and model.n_actions == basis.n_actions
    env = HexapodParallelEnv(**options)
    assert env.action_space("L1").n == basis.n_actions
    for leg in range(model.n_legs):
        if leg not in model.faults:  # a faulty leg ignores its actions
            np.testing.assert_array_equal(model.leg_next[leg], basis.table)


@pytest.mark.parametrize(
    ("next_zone", "match"),
    [
        ([[0, 1]], "row per zone"),
        ([[0, 1], [1]], "row per zone"),
        ([[0.0, 1.0], [1.0, 0.0]], "row per zone"),
        ([[True, False], [False, True]], "row per zone"),
        ([[0, 1], [1, 2]], r"zone indices in \[0, 2\)"),
        ([[0, 1], [1, -1]], r"zone indices in \[0, 2\)"),
        ([[1, 1], [1, 0]], "no action keeps a leg in zone 0"),
    ],
)
def test_a_bad_basis_is_refused_naming_it(next_zone, match):
    with pytest.raises(ValueError, match=rf"^basis 'mine'.*{match}"):
        Basis("mine", next_zone)


def test_a_basis_needs_a_name_and_the_zones_it_is_made_for():
    with pytest.raises(ValueError, match=r"^basis: a basis needs a name"):
        Basis("", [[0, 1], [1, 0]])
    with pytest.raises(ValueError, match=r"^basis: 'skip' is defined over 4 zones.*has 3"):
        HexapodConfig(basis=SKIP)
    with pytest.raises(ValueError, match=r"^basis: expected one of \('cyclic', 'goto'\)"):
        HexapodConfig(basis="skip")


def test_a_failed_goto_action_stays_even_with_two_zones():
    """Two actions do not make a basis cyclic: with goto over two zones, action 1 (go to B) that
    fails keeps every leg in B, in the env as in the model."""
    options = {"zones": FRONT_BACK, "basis": "goto", "p_fail": 1.0, "init": "BBBBBB"}
    env = HexapodParallelEnv(**options)
    env.reset(seed=0)
    _, _, _, _, infos = env.step(dict.fromkeys(env.agents, 1))
    assert infos["L1"]["zones"] == "BBBBBB"
    model = env.model
    start = model.parse_init("BBBBBB")[None]
    fail = np.ones_like(start, dtype=bool)
    assert model.discretization.format(model.step(start, np.ones_like(start), fail)[0][0]) == (
        "BBBBBB"
    )
    env = HexapodParallelEnv(**{**options, "init": "AAAAAA"})  # the same with goto A from A
    env.reset(seed=0)
    assert env.step(dict.fromkeys(env.agents, 1))[4]["L1"]["zones"] == "AAAAAA"


@pytest.mark.parametrize("p_fail", [0.5, 1.0])
@pytest.mark.parametrize("options", VARIANTS.values(), ids=VARIANTS.keys())
def test_compiled_and_per_leg_steps_agree_over_the_whole_table(options, p_fail):
    """Every (joint state, joint action), with failures drawn: the batch's compiled step gives what
    HexapodModel.step gives with the same failures (those the batch drew, failures first)."""
    model = HexapodModel(HexapodConfig(**options, p_fail=p_fail))
    assert model.compilable
    states, joint = np.divmod(
        np.arange(model.n_states * model.n_joint_actions), model.n_joint_actions
    )
    robots = RobotBatch(model, states.size)
    robots.state[:] = states
    zones = robots.zones
    outcome = robots.step_joint(joint, np.random.default_rng(1))
    fail = robots.failures.bits(robots.failures.draw(np.random.default_rng(1), states.size))
    next_zones, strokes, fallen = model.step(zones, model.decode_action(joint), fail)
    np.testing.assert_array_equal(robots.zones, next_zones)
    np.testing.assert_array_equal(outcome.fallen, fallen)
    np.testing.assert_array_equal(outcome.clicks, model.clicks(strokes))
    unfailed, _, _ = model.step(zones, model.decode_action(joint))
    assert (next_zones != unfailed).any()  # the failures kept legs that would have moved
    if p_fail == 1.0:
        np.testing.assert_array_equal(next_zones, model.hold_lifted(zones.copy()))
