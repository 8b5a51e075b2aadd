"""RobotBatch beyond its two paths' agreement: step counts, actions that always fail, when it
draws random numbers, and its observations."""

import numpy as np
import pytest

from hexapod_envs import HexapodConfig, HexapodModel
from hexapod_envs.simulator import RobotBatch


@pytest.mark.parametrize("options", [{}, {"p_fail": 0.2, "slip_std": 0.1}, {"basis": "goto"}])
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


@pytest.mark.parametrize("n_pairs", [3, 4])  # compiled tables, and the model's own step
def test_actions_that_always_fail_leave_every_leg_in_its_zone(n_pairs):
    """``p_fail=1`` with the goto basis (where failing is not clearing a bit): however the
    robots act, no zone changes."""
    model = HexapodModel(HexapodConfig(n_pairs=n_pairs, basis="goto", p_fail=1.0, init="random"))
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
