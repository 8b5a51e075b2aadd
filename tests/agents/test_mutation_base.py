"""Bootstrapping in a batch where some agents terminated and others did not, and without a
discount on an infinite floor."""

import math

import pytest
from matrix_games import AGENTS, MatrixGameEnv, penalty

from agents.base import Transition
from agents.q_learning import DistributedQ, IndependentQ


def split_step(reward: float) -> Transition:
    """Both agents play action 0 and get ``reward``; ``agent_0`` terminates, ``agent_1`` goes on."""
    both = dict.fromkeys(AGENTS, 0)
    return Transition(
        both, both, dict.fromkeys(AGENTS, reward), both,
        {"agent_0": True, "agent_1": False}, dict.fromkeys(AGENTS, False),
    )  # fmt: skip


def test_only_the_agents_that_go_on_bootstrap():
    learner = IndependentQ(
        MatrixGameEnv(penalty(), rounds=2), gamma=0.5, alpha=1.0, initial_value=2.0
    )
    learner.update(split_step(3.0))
    assert learner.q["agent_0"][0, 0] == 3.0 and learner.q["agent_1"][0, 0] == 3.0 + 0.5 * 2.0


def test_the_floor_of_each_transition_bounds_only_the_agents_that_go_on():
    learner = DistributedQ(MatrixGameEnv(penalty(), rounds=2), gamma=0.5)
    learner.update(split_step(-4.0))  # the bound is the smallest reward seen: -4 / (1 - 0.5)
    assert learner.q["agent_0"][0, 0] == -4.0 and learner.q["agent_1"][0, 0] == -4.0 + 0.5 * -8.0


@pytest.mark.parametrize("terminated", [False, True])
def test_no_discount_adds_nothing_even_to_an_infinite_floor(terminated):
    learner = DistributedQ(MatrixGameEnv(penalty(), rounds=2), gamma=0.0, reward_min=-math.inf)
    both = dict.fromkeys(AGENTS, 0)
    step = Transition(
        both, both, dict.fromkeys(AGENTS, 5.0), both,
        dict.fromkeys(AGENTS, terminated), dict.fromkeys(AGENTS, False),
    )  # fmt: skip
    learner.update(step)
    assert learner.q["agent_0"][0, 0] == 5.0 and learner.q["agent_1"][0, 0] == 5.0
