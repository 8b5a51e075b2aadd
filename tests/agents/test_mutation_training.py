"""The learning loop's corners: saved budgets at their bounds, the episode a callback is given
(length, every agent's return, an agent that joins late, the last infos), an env that leaves no
one to learn, and the robot runs' step records and their check of robots that draw."""

from typing import ClassVar

import numpy as np
import pytest
from gymnasium import spaces
from matrix_games import AGENTS, MatrixGameEnv, penalty
from pettingzoo import ParallelEnv
from tqdm import tqdm

from agents.base import TabularLearner
from agents.callbacks import Callback, CallbackList
from agents.q_learning import DistributedQ, IndependentQ
from agents.schedules import ConstantSchedule
from agents.training import (
    EPISODE_SEEDS,
    Budget,
    EnvEpisodes,
    RobotRuns,
    Runs,
    epsilon_greedy,
    learn_runs,
)
from hexapod_envs import kafka_v0


@pytest.mark.parametrize("saved", [["steps", 1, 0], ["steps", 1, 1], ["episodes", 7, 0]])
def test_a_saved_budget_reads_back_at_its_bounds(saved):
    assert Budget.from_saved(saved).to_saved() == saved


@pytest.mark.parametrize(
    ("saved", "option"),
    [
        (["steps", 5], "budget"),
        (["steps", 5, 0, 0], "budget"),
        (["steps", 0, 0], "budget total"),
        (["steps", -1, 0], "budget total"),
        (["episodes", 5, -1], "budget elapsed"),
        (["episodes", 5, 6], "budget elapsed"),
    ],
)
def test_a_bad_saved_budget_is_refused_by_name(saved, option):
    with pytest.raises(ValueError, match=rf"^{option}: "):
        Budget.from_saved(saved)


class LateJoiner(MatrixGameEnv):
    """A repeated matrix game that ``agent_1`` joins at the second round."""

    def reset(self, seed=None, options=None):
        observations, _ = super().reset(seed, options)
        self.agents = ["agent_0"]
        return {"agent_0": observations["agent_0"]}, {"agent_0": {"round": 0}}

    def step(self, actions):
        joins = self.agents == ["agent_0"]
        observations, rewards, terminations, truncations, _ = super().step(
            {"agent_1": 0, **actions}
        )
        if joins and self.agents:
            self.agents = list(AGENTS)
        return observations, rewards, terminations, truncations, {"round": self._round}


class EpisodeLog(Callback):
    """Every step's rewards and infos, and every episode the loop reports."""

    def __init__(self) -> None:
        self.rewards, self.infos, self.episodes = [], [], []

    def on_step(self, transition, infos) -> bool:
        self.rewards.append(dict(transition.rewards))
        self.infos.append(infos)
        return True

    def on_episode_end(self, episode) -> bool:
        self.episodes.append(episode)
        return True


@pytest.mark.parametrize(
    "env", [MatrixGameEnv(penalty(), rounds=4), LateJoiner(penalty(), rounds=4)]
)
def test_each_episode_reports_its_length_every_agents_return_and_the_last_infos(env):
    log = EpisodeLog()
    IndependentQ(env, seed=3).learn(env, episodes=5, callbacks=log)
    assert [e.length for e in log.episodes] == [4] * 5
    for k, episode in enumerate(log.episodes):
        steps = log.rewards[4 * k : 4 * k + 4]
        want = {a: sum(step.get(a, 0.0) for step in steps) for a in AGENTS}
        assert episode.returns == pytest.approx(want) and episode.finished
        assert episode.infos == log.infos[4 * k + 3]


class Deserted(MatrixGameEnv):
    """A matrix game whose reset leaves no agent."""

    def reset(self, seed=None, options=None):
        super().reset(seed, options)
        self.agents = []
        return {}, {}


def test_an_env_that_resets_to_no_agents_is_refused():
    env = Deserted(penalty())
    with pytest.raises(ValueError, match=r"^env: "):
        IndependentQ(env).learn(env, episodes=1)


class Strayed(MatrixGameEnv):
    """A matrix game whose reset gives ``stray`` as its agents' observations."""

    def __init__(self, stray: dict) -> None:
        super().__init__(penalty())
        self.stray = stray

    def reset(self, seed=None, options=None):
        super().reset(seed, options)
        self.agents = list(self.stray)
        return dict(self.stray), {}


@pytest.mark.parametrize("stray", [{"agent_0": 0, "agent_9": 0}, {"agent_0": 0, "agent_1": 5}])
def test_an_unknown_agent_or_an_observation_outside_its_space_is_refused(stray):
    env = Strayed(stray)
    with pytest.raises(ValueError, match=r"^observations: "):
        IndependentQ(env).learn(env, episodes=1)


class ScalarLog(Callback):
    """The learner's scalars after every step."""

    def __init__(self) -> None:
        self.seen = []

    def on_step(self, transition, infos) -> bool:
        self.seen.append((dict(self.learner.scalars), transition.rewards["agent_0"]))
        return True


def test_a_callback_reads_the_learners_scalars_as_of_its_step():
    """``reward_low`` is the smallest reward so far, at every step of a single run."""
    env = MatrixGameEnv(penalty(), rounds=3)
    log = ScalarLog()
    DistributedQ(env, seed=1).learn(env, steps=30, callbacks=log)
    lows = np.minimum.accumulate([reward for _, reward in log.seen])
    assert [scalars["reward_low"] for scalars, _ in log.seen] == lows.tolist()


def test_a_table_view_follows_every_learn_call():
    env = MatrixGameEnv(penalty(), rounds=3)
    learner = IndependentQ(env, seed=2)
    view = learner.q["agent_0"]
    for _ in range(3):
        learner.learn(env, steps=6)
        np.testing.assert_array_equal(view, learner.q["agent_0"])
    assert np.shares_memory(view, learner.arrays["q"]) and view.any()


def robot_runs(n: int, **kwargs) -> RobotRuns:
    env = kafka_v0.parallel_env(init="BCBCBC", max_cycles=3)
    return RobotRuns(env.make_robots(n), env.max_cycles, None, **kwargs)


@pytest.mark.parametrize("n", [1, 2])
def test_robot_runs_record_their_steps_only_when_asked(n):
    for record in (False, True):
        runs = robot_runs(n, **({"record_steps": True} if record else {}))
        runs.reset(list(range(n)))
        for _ in range(3):
            runs.step(np.zeros((runs.model.n_legs, n), dtype=np.int64))
        assert len(runs.outcomes) == (3 if record else 0)
        assert [r.shape for r in runs.returns] == [(n,)]


class SecretlyDrawing:
    """Robots that say they draw nothing and draw at every reset."""

    def __init__(self, robots) -> None:
        self.robots, self.model, self.n = robots, robots.model, robots.n

    def draws_random(self, init=None) -> bool:
        return False

    def reset(self, rng, init=None) -> None:
        rng.random()
        self.robots.reset(rng, init)

    def observe_index(self) -> np.ndarray:
        return self.robots.observe_index()


def test_robots_that_draw_though_they_said_not_are_caught():
    env = kafka_v0.parallel_env(init="BCBCBC", max_cycles=3)
    honest = RobotRuns(env.make_robots(2), 3, None)
    honest.reset([0, 1])
    honest.check_idle()
    runs = RobotRuns(SecretlyDrawing(env.make_robots(2)), 3, None)
    runs.reset([0, 1])
    with pytest.raises(RuntimeError, match="drew random numbers"):
        runs.check_idle()


class SeedLog(MatrixGameEnv):
    """A matrix game that keeps the seed of every reset."""

    def __init__(self) -> None:
        super().__init__(penalty(), rounds=2)
        self.seeds = []

    def reset(self, seed=None, options=None):
        self.seeds.append(seed)
        return super().reset(seed, options)


def test_each_episode_is_seeded_by_the_next_double_of_the_learners_generator():
    env = SeedLog()
    IndependentQ(env, seed=7, exploration=ConstantSchedule(0.0)).learn(env, episodes=3)
    rng = np.random.default_rng(7)
    want = []
    for _ in range(3):  # an episode seed, then 2 steps of (2, n_agents) exploration numbers
        want.append(int(rng.random() * EPISODE_SEEDS))
        rng.random((2, 2, 2))
    assert env.seeds == want and len(set(want)) == 3 and max(want) > 2**20


def test_exploration_takes_a_uniform_action_at_the_schedules_rate():
    """Q stays 0 (no reward), so the greedy action is 0: with ``p_explore = 0.5`` and 3 actions
    each agent takes 0 with probability 1/2 + 1/6 and each other action with 1/6."""
    env = MatrixGameEnv(np.zeros((3, 3)), rounds=50)
    log = EpisodeLog()
    actions = []
    log.on_step = lambda transition, infos: actions.append(list(transition.actions.values())) or 1
    IndependentQ(env, seed=0, exploration=ConstantSchedule(0.5)).learn(
        env, steps=3000, callbacks=log
    )
    share = np.bincount(np.ravel(actions), minlength=3) / np.size(actions)
    np.testing.assert_allclose(share, [2 / 3, 1 / 6, 1 / 6], atol=0.02)


def test_a_bar_shows_only_when_asked(capsys, monkeypatch):
    monkeypatch.setattr(tqdm, "monitor_interval", 0)
    env = MatrixGameEnv(penalty(), rounds=2)
    IndependentQ(env, seed=0).learn(env, steps=4)
    assert capsys.readouterr().err == ""
    IndependentQ(env, seed=0).learn(env, steps=4, progress_bar=True)
    assert "independent_q" in capsys.readouterr().err


def test_several_runs_need_episodes_of_known_length():
    env = MatrixGameEnv(penalty(), rounds=2)
    learners = [IndependentQ(env, seed=s) for s in (0, 1)]
    source = EnvEpisodes(env, learners[0].layout, None)
    with pytest.raises(ValueError, match=r"^runs: "):
        learn_runs(Runs(learners), source, Budget.of(1, None), CallbackList([]))


def test_runs_stack_different_tables_and_hand_each_its_own_back():
    env = MatrixGameEnv(penalty(), rounds=2)
    learners = [IndependentQ(env, seed=s).learn(env, steps=20 * s + 4) for s in (0, 1, 2)]
    before = [learner.arrays["q"].copy() for learner in learners]
    assert not np.array_equal(before[0], before[1])
    Runs(learners).release()
    for learner, q in zip(learners, before, strict=True):
        np.testing.assert_array_equal(learner.arrays["q"], q)


class HalfCount(TabularLearner):
    """A rule that only counts its update calls, by halves, in an integer-valued scalar."""

    name = "half_count"

    def initial_arrays(self):
        return {"q": self.value_array(0.0)}

    def initial_scalars(self):
        return {"count": 0}

    def update_batch(self, arrays, batch):
        arrays["count"][np.unique(batch.runs)] += 0.5


def test_a_scalar_given_as_an_integer_is_learned_as_a_float():
    env = MatrixGameEnv(penalty(), rounds=2)
    assert HalfCount(env, seed=0).learn(env, steps=5).scalars == {"count": 2.5}


class Quartet(ParallelEnv):
    """One step of four agents, of which ``agent_1`` sits out; every action pays 1."""

    metadata: ClassVar[dict] = {"name": "quartet_v0"}
    possible_agents: ClassVar[list[str]] = [f"agent_{i}" for i in range(4)]

    def observation_space(self, agent):
        return spaces.Discrete(1)

    def action_space(self, agent):
        return spaces.Discrete(2)

    def reset(self, seed=None, options=None):
        self.agents = ["agent_0", "agent_2", "agent_3"]
        return dict.fromkeys(self.agents, 0), {a: {} for a in self.agents}

    def step(self, actions):
        acted, self.agents = list(actions), []
        done = dict.fromkeys(acted, True)
        return dict.fromkeys(acted, 0), dict.fromkeys(acted, 1.0), done, done, {}


def test_agents_sharing_a_table_update_it_in_turn_when_some_sit_out():
    """agent_0 and agent_2 share table x (and the same cell): the second update reads the
    first one's, 0.5 then 0.75, also with agent_1 (of table y) out of the episode."""
    env = Quartet()
    share = {"agent_0": "x", "agent_1": "y", "agent_2": "x", "agent_3": "y"}
    learner = IndependentQ(env, share=share, alpha=0.5, exploration=ConstantSchedule(0.0))
    learner.learn(env, episodes=1)
    assert learner.q["x"][0, 0] == 0.75 and learner.q["y"][0, 0] == 0.5


def test_an_action_explores_exactly_where_its_draw_is_below_p_explore():
    """``explore_draw < p_explore`` explores (strictly): a draw equal to ``p_explore`` keeps the
    greedy action, so ``p_explore = 0`` never explores, even on a draw of 0; the random action is
    the action draw scaled to the agent's actions, rounded down."""
    greedy = np.array([1, 1, 1, 1])
    explore = np.array([0.0, 0.25, 0.2499, 0.9])
    picked = epsilon_greedy(greedy, explore, np.array([0.0, 0.5, 0.99, 0.5]), 4, 0.25)
    assert picked.tolist() == [0, 1, 3, 1]
    assert epsilon_greedy(greedy, np.zeros(4), np.full(4, 0.99), 4, 0.0).tolist() == [1, 1, 1, 1]
    per_agent = epsilon_greedy(greedy[:2], np.zeros(2), np.full(2, 0.5), np.array([2, 6]), 1.0)
    assert per_agent.tolist() == [1, 3]
