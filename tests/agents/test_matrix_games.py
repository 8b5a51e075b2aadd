"""What the literature reports of independent learners on cooperative matrix games, over 50 seeds.

Claus & Boutilier (1998), Lauer & Riedmiller (2000), Kapetanakis & Kudenko (2002), Matignon et al.
(2007): independent Q-learners miss the climbing game's optimum and settle on the penalty game's
safe action; optimistic learners (distributed Q) solve the deterministic games but are fooled by
the partially stochastic climbing game, where hysteretic learners cope better. The paper's
cooperative Q-learning is measured here too: on one-step games it behaves like the optimistic
learners (its ``r_max`` is their optimism, and there is no next state to bootstrap on).

Every learner: 200 one-step episodes (FMQ and lenient Q, whose papers play games for thousands of
rounds: 1000), ``p_explore`` linear from 1 to 0 over the first 80% (so every joint action is
tried early and the last episodes are greedy); the outcome of a seed is the greedy joint action at
the end. FMQ (Kapetanakis & Kudenko 2002) and lenient Q-learning (Wei & Luke 2016) find the
climbing game's optimum in nearly every seed, the partially stochastic one's in most.
"""

from __future__ import annotations

from collections import Counter
from functools import cache

import pettingzoo.test as pzt
import pytest
from matrix_games import climbing_game, penalty_game, stochastic_climbing_game

from agents.registry import LEARNERS
from agents.schedules import LinearSchedule

SEEDS = range(50)
EPISODES = 200
LONGER = {"fmq": 1000, "lenient_q": 1000}
"""Episodes of the learners whose papers' games last longer."""
GAMES = {
    "climbing": climbing_game,
    "stochastic climbing": stochastic_climbing_game,
    "penalty": penalty_game,
}
OPTIONS = {"hysteretic_q": {"alpha": 0.3, "beta": 0.01}}


@cache
def outcomes(learner: str, game: str) -> Counter:
    """How often each greedy joint action (``"aa"``, ``"bc"``, ...) ends a run, over the seeds."""
    counts: Counter = Counter()
    for seed in SEEDS:
        env = GAMES[game]()
        agent = LEARNERS[learner](
            env,
            seed=seed,
            exploration=LinearSchedule(1.0, 0.0, fraction=0.8),
            **OPTIONS.get(learner, {}),
        )
        agent.learn(env, episodes=LONGER.get(learner, EPISODES))
        actions = agent.greedy_controller().act({"agent_0": 0, "agent_1": 0})
        counts["abc"[actions["agent_0"]] + "abc"[actions["agent_1"]]] += 1
    return counts


def share(learner: str, game: str, *joint_actions: str) -> float:
    """The fraction of seeds ending on any of ``joint_actions``."""
    counts = outcomes(learner, game)
    return sum(counts[a] for a in joint_actions) / len(SEEDS)


@pytest.mark.parametrize("make", GAMES.values())
def test_the_games_are_parallel_envs(make):
    pzt.parallel_api_test(make(), num_cycles=5)
    pzt.parallel_api_test(make(rounds=3, observation="last"), num_cycles=5)


def test_stochastic_climbing_pays_14_or_0_with_equal_odds():
    env = stochastic_climbing_game()
    env.reset(seed=0)
    paid = []
    for _ in range(2000):
        env.reset()
        paid.append(env.step({"agent_0": 1, "agent_1": 1})[1]["agent_0"])
    assert set(paid) == {0.0, 14.0} and abs(sum(paid) / len(paid) - 7.0) < 0.5


def test_independent_q_misses_the_climbing_optimum():
    assert share("independent_q", "climbing", "aa") <= 0.2


def test_distributed_and_cooperative_q_solve_the_deterministic_climbing_game():
    assert share("distributed_q", "climbing", "aa") == 1.0
    assert share("cooperative_q", "climbing", "aa") == 1.0
    assert share("hysteretic_q", "climbing", "aa") >= 0.7


def test_the_stochastic_climbing_game_fools_the_optimists_more_than_hysteretic_q():
    fooled = share("distributed_q", "stochastic climbing", "bb")
    assert fooled >= 0.9
    assert share("cooperative_q", "stochastic climbing", "bb") >= 0.9  # r_max keeps the 14
    assert share("hysteretic_q", "stochastic climbing", "bb") <= fooled - 0.3
    assert share("hysteretic_q", "stochastic climbing", "aa") >= 0.35


def test_the_penalty_game_independent_learners_play_safe_optimists_find_an_optimum():
    assert share("independent_q", "penalty", "bb") >= 0.8
    for learner in ("distributed_q", "cooperative_q"):
        assert share(learner, "penalty", "aa", "cc") == 1.0, learner
    assert share("hysteretic_q", "penalty", "aa", "cc") >= 0.9


def test_how_the_optimists_coordinate_between_the_two_penalty_optima():
    # distributed Q keeps the first optimum found (its policy changes only on strict improvement):
    # both optima occur across seeds; cooperative Q's tie between (a, a) and (c, c) goes to the
    # lowest action index, the same for both agents
    assert outcomes("distributed_q", "penalty")["aa"] >= 3
    assert outcomes("distributed_q", "penalty")["cc"] >= 3
    assert share("cooperative_q", "penalty", "aa") == 1.0


@pytest.mark.parametrize("learner", ["fmq", "lenient_q"])
def test_fmq_and_lenient_q_climb_to_the_optimum_stochastic_or_not(learner):
    assert share(learner, "climbing", "aa") >= 0.9
    assert share(learner, "stochastic climbing", "aa") > 0.5
    assert share(learner, "stochastic climbing", "aa") > share(
        "distributed_q", "stochastic climbing", "aa"
    )
