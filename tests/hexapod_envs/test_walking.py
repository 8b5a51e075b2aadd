"""The one walker (hexapod_envs/walking.py) on the kinematic robots: the model's own trajectory,
policy rows shared by robots, and every bad input."""

import numpy as np
import pytest

from hexapod_envs import HexapodConfig, HexapodModel
from hexapod_envs.analysis import (
    solve_average_reward,
    successors,
    trajectory,
    tripod_cycle,
    tripod_policy,
)
from hexapod_envs.simulator import RobotBatch
from hexapod_envs.walking import walk


def robots_at(model, n, init=None):
    """``n`` kinematic robots reset to ``init``, and the generator to walk them with."""
    robots, rng = RobotBatch(model, n), np.random.default_rng(0)
    robots.reset(rng, init)
    return robots, rng


def test_a_walk_on_the_model_is_its_exact_trajectory():
    model = HexapodModel(HexapodConfig(zones=4, init="random"))
    policies = np.random.default_rng(1).integers(0, model.n_joint_actions, (5, model.n_states))
    robots, rng = robots_at(model, 5)
    first = robots.state.copy()
    walked = walk(robots, policies, 30, rng)
    states = trajectory(successors(model, policies), first, 30).T
    np.testing.assert_array_equal(walked.states, states)
    actions = policies[np.arange(5), states[:-1]]
    np.testing.assert_array_equal(walked.clicks, model.tables.clicks[states[:-1], actions])
    np.testing.assert_array_equal(walked.fallen, model.tables.fallen[states[:-1], actions])
    np.testing.assert_array_equal(walked.reward, walked.clicks - model.fall_clicks * walked.fallen)
    np.testing.assert_array_equal(walked.falls, walked.fallen.sum(axis=0))


def test_the_optimum_and_the_tripod_walk_their_speeds():
    kafka = HexapodModel(HexapodConfig(init="BCBCBC"))
    robots, rng = robots_at(kafka, 1)
    optimum = walk(robots, solve_average_reward(kafka).policy, 40, rng)
    assert optimum.speed[0] == 6.0 and optimum.mean_reward[0] == 6.0 and optimum.falls[0] == 0
    cruse = HexapodModel(HexapodConfig(zones=4))
    cycle = tripod_cycle(cruse)
    robots, rng = robots_at(cruse, 1, cruse.decode_state(cycle[0]))
    tripod = walk(robots, tripod_policy(cruse), 24, rng)
    assert tripod.speed[0] == 4.0 and tripod.falls[0] == 0
    np.testing.assert_array_equal(tripod.states[:, 0], np.resize(cycle, 25))


def test_robots_share_policy_rows_by_policy_of():
    model = HexapodModel(HexapodConfig(init="random"))
    policies = np.random.default_rng(2).integers(0, model.n_joint_actions, (2, model.n_states))
    robots, rng = robots_at(model, 6)
    first = robots.state.copy()
    of = np.array([0, 1, 1, 0, 1, 0])
    shared = walk(robots, policies, 12, rng, policy_of=of)
    again, rng = robots_at(model, 6)
    np.testing.assert_array_equal(again.state, first)
    np.testing.assert_array_equal(walk(again, policies[of], 12, rng).states, shared.states)


def test_bad_walks_are_value_errors_naming_the_argument():
    model = HexapodModel(HexapodConfig())
    robots, rng = robots_at(model, 2)
    policy = np.zeros(model.n_states, dtype=np.int64)
    with pytest.raises(ValueError, match="steps: expected an integer >= 1"):
        walk(robots, policy, 0, rng)
    with pytest.raises(ValueError, match=r"policy: expected integers in \[0, 64\)"):
        walk(robots, policy + model.n_joint_actions, 3, rng)
    with pytest.raises(ValueError, match=r"policy: expected an integer array of shape \(2, 729\)"):
        walk(robots, np.zeros((3, model.n_states), dtype=np.int64), 3, rng)
    with pytest.raises(ValueError, match=r"policy_of: expected integers in \[0, 3\)"):
        walk(robots, np.zeros((3, model.n_states), dtype=np.int64), 3, rng, policy_of=[0, 3])
