"""The Q-learners' corners the update-rule tests leave open: hysteretic rates on small errors, the
reward bound of distributed Q-learning at its ends, and which option a double bad input names."""

import math

import numpy as np
import pytest
from matrix_games import MatrixGameEnv, climbing_game, penalty, penalty_game
from test_learners import one_step

from agents.q_learning import DistributedQ, HystereticQ


def test_hysteretic_q_takes_every_gain_at_alpha_and_every_loss_at_beta():
    rewards = np.array([-3.0, -1.0, -0.5, -0.01, 0.0, 0.01, 0.25, 0.5, 0.99, 1.0, 3.0])
    learned = []
    for reward in rewards:  # one update of Q = 0 each: the TD error is the reward
        learner = HystereticQ(penalty_game(), alpha=0.5, beta=0.1)
        learner.update(one_step((0, 0), float(reward)))
        learned.append(learner.q["agent_0"][0, 0])
    np.testing.assert_allclose(learned, np.where(rewards >= 0, 0.5, 0.1) * rewards)


@pytest.mark.parametrize(("alpha", "beta"), [(0.0, 0.0), (0.0, 0.01), (1.5, 1.5), (2.5, 2.0)])
def test_a_bad_alpha_is_named_even_when_beta_is_bad_beside_it(alpha, beta):
    with pytest.raises(ValueError, match=rf"^alpha: .*got {alpha!r}"):
        HystereticQ(climbing_game(), alpha=alpha, beta=beta)


def test_distributed_q_takes_minus_infinity_as_reward_bound_on_one_step_games():
    learner = DistributedQ(climbing_game(), reward_min=-math.inf)
    assert learner.reward_min == -math.inf
    learner.update(one_step((0, 0), 11.0))  # terminal: no bootstrap on the infinite bound
    learner.update(one_step((0, 1), -30.0))
    assert learner.q["agent_0"][0, 0] == 11.0 and learner.q["agent_1"][0, 1] == -30.0


def test_distributed_q_accepts_a_reward_at_its_bound():
    env = MatrixGameEnv(penalty(), rounds=2, observation="last")
    learner = DistributedQ(env, gamma=0.5, reward_min=-100.0)
    learner.update(one_step((0, 2), -100.0, terminated=False, obs=[3, 3], next_obs=[0, 2]))
    assert learner.q["agent_0"][15, 0] == pytest.approx(-100.0 + 0.5 * -100.0 / (1 - 0.5))
