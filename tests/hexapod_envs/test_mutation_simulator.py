"""RobotBatch beyond its two paths' agreement: step counts, actions that always fail, when it
draws random numbers, and its observations."""

import numpy as np
import pytest

from hexapod_envs import Basis, HexapodConfig, HexapodModel
from hexapod_envs.simulator import FailureSampler, RobotBatch


@pytest.mark.parametrize(
    "options", [{}, {"p_fail": 0.2, "slip_std": 0.1}, {"basis": "goto"}, {"n_pairs": 4}]
)
def test_each_step_counts_once_on_either_path(options):
    model = HexapodModel(HexapodConfig(**options))
    one, batch = RobotBatch(model, 1), RobotBatch(model, 3)
    rng = np.random.default_rng(0)
    one.reset(rng)
    batch.reset(rng)
    for k in range(1, 6):
        one.step_one(k % model.n_joint_actions, rng)
        batch.step_joint(np.full(3, k % model.n_joint_actions), rng)
        assert one.steps.tolist() == [k] and batch.steps.tolist() == [k] * 3
    assert batch.steps.dtype == np.int64


BACKWARDS = Basis("backwards", [[2, 0], [0, 1], [1, 2]])
"""Two actions, the second the one that stays: failing is not clearing an action's bit."""


@pytest.mark.parametrize(
    ("n_pairs", "basis"), [(3, "goto"), (4, "goto"), (3, BACKWARDS), (3, "cyclic")]
)  # compiled tables, and the model's own step (4 pairs)
def test_actions_that_always_fail_leave_every_leg_in_its_zone(n_pairs, basis):
    """``p_fail=1``: however the robots act, no zone changes, whichever action stays."""
    model = HexapodModel(HexapodConfig(n_pairs=n_pairs, basis=basis, p_fail=1.0, init="random"))
    robots = RobotBatch(model, 4)
    rng = np.random.default_rng(1)
    robots.reset(rng)
    start = robots.state.copy()
    for _ in range(5):
        robots.step(rng.integers(0, model.n_actions, (4, model.n_legs)), rng)
        np.testing.assert_array_equal(robots.state, start)


@pytest.mark.parametrize(
    ("options", "init", "draws"),
    [
        ({"init": "BCBCBC"}, None, False),
        ({"init": "BCBCBC"}, "random", True),
        ({}, None, True),
        ({}, "BCBCBC", False),
        ({"init": "BCBCBC", "p_fail": 0.1}, None, True),
        ({"init": "BCBCBC", "slip_std": 0.1}, None, True),
    ],
)
def test_a_batch_draws_random_numbers_only_when_something_is_random(options, init, draws):
    model = HexapodModel(HexapodConfig(**options))
    robots = RobotBatch(model, 2)
    assert robots.draws_random(init) is draws
    rng = np.random.default_rng(2)
    before = rng.bit_generator.state
    robots.reset(rng, init)
    robots.step_joint(np.zeros(2, dtype=np.int64), rng)
    assert (rng.bit_generator.state != before) is draws


@pytest.mark.parametrize("n_pairs", [3, 8])  # through the observation table, and without one
def test_a_batchs_observations_are_each_legs_index_of_its_joint_state(n_pairs):
    model = HexapodModel(HexapodConfig(n_pairs=n_pairs, init="random", coupling="sparse"))
    assert (model.observation_table is None) is (n_pairs == 8)
    robots = RobotBatch(model, 5)
    robots.reset(np.random.default_rng(3))
    observed = robots.observe_index()
    assert observed.shape == (5, model.n_legs)
    np.testing.assert_array_equal(observed, model.observe_index(robots.zones))


def test_one_generator_per_robot_makes_each_robot_a_batch_of_one():
    """Random starts, failures and slip drawn from a generator per robot: robot ``i`` of the
    batch is a batch of one with generator ``i``; a wrong number of generators is refused."""
    model = HexapodModel(HexapodConfig(p_fail=0.3, slip_std=0.2, init="random"))
    batch, alone = RobotBatch(model, 3), [RobotBatch(model, 1) for _ in range(3)]
    mine = [np.random.default_rng(10 + i) for i in range(3)]
    theirs = [[np.random.default_rng(10 + i)] for i in range(3)]
    batch.reset(mine)
    for robot, rng in zip(alone, theirs, strict=True):
        robot.reset(rng)
    actions = np.random.default_rng(0).integers(0, model.n_joint_actions, (20, 3))
    for joint in actions:
        outcome = batch.step_joint(joint, mine)
        for i, (robot, rng) in enumerate(zip(alone, theirs, strict=True)):
            single = robot.step_joint(joint[i : i + 1], rng)
            assert (outcome.reward[i], batch.state[i]) == (single.reward[0], robot.state[0])
    with pytest.raises(ValueError, match=r"^rng: expected a generator or 3 of them"):
        batch.reset(mine[:2])


def test_random_starts_reach_every_zone_of_every_leg():
    model = HexapodModel(HexapodConfig(zones=4, init="random"))
    robots = RobotBatch(model, 400)
    robots.reset(np.random.default_rng(4))
    for leg in range(model.n_legs):
        assert set(robots.zones[:, leg].tolist()) == {0, 1, 2, 3}


@pytest.mark.parametrize("n", [1, 2, 5, 6])
def test_a_batch_of_n_failures_takes_half_a_raw_word_per_robot(n):
    """``ceil(n / 2)`` raw words for ``n`` robots, so that streams stay where documented."""
    rng, twin = np.random.default_rng(5), np.random.default_rng(5)
    FailureSampler(6, 0.2).draw(rng, n)
    twin.bit_generator.random_raw(-(-n // 2))
    assert rng.bit_generator.state == twin.bit_generator.state


def test_resetting_a_mask_resets_only_those_robots():
    model = HexapodModel(HexapodConfig(init="random"))
    robots = RobotBatch(model, 3)
    rng = np.random.default_rng(6)
    robots.reset(rng, "BCBCBC")
    robots.step_joint(np.full(3, 7), rng)
    kept = (robots.state[1], robots.odometer[1])
    robots.reset(rng, mask=np.array([True, False, True]))
    assert (robots.state[1], robots.odometer[1]) == kept
    assert robots.steps.tolist() == [0, 1, 0] and robots.odometer[[0, 2]].tolist() == [0.0, 0.0]


@pytest.mark.parametrize("p", [0.2, 0.7])
def test_a_generator_per_robot_draws_each_robot_the_mask_draw_one_draws(p):
    sampler = FailureSampler(6, p)
    mine = [np.random.default_rng(20 + i) for i in range(4)]
    theirs = [np.random.default_rng(20 + i) for i in range(4)]
    for _ in range(50):
        masks = sampler.draw(mine, 4)
        assert masks.tolist() == [sampler.draw_one(g) for g in theirs]
