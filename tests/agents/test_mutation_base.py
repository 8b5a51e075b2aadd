"""Bootstrapping in a batch where some agents terminated and others did not, and without a
discount on an infinite floor; ``row_max`` / ``row_argmax`` off their fast path; a scalar floor;
learners saved before learning and files whose scalars are wrong; the messages that name what
is wrong; no progress bar unless asked for."""

import json
import math

import numpy as np
import pytest
from matrix_games import AGENTS, MatrixGameEnv, penalty

from agents.base import TabularLearner, Transition, TransitionBatch, row_argmax, row_max
from agents.q_learning import DistributedQ, IndependentQ
from agents.schedules import ConstantSchedule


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


@pytest.mark.parametrize("dtype", [np.int64, np.float32])
def test_two_columns_of_other_dtypes_are_reduced_as_numpy_does(dtype):
    values = np.array([[3, 1], [-2, 7], [5, 5], [0, -4]], dtype=dtype)
    rows = np.array([3, 0, 2, 1, 1])
    np.testing.assert_array_equal(row_max(values, rows), [0, 3, 5, 7, 7])
    np.testing.assert_array_equal(row_argmax(values, rows), [0, 0, 0, 1, 1])


def test_rows_of_any_shape_reduce_over_the_actions_only():
    values = np.array([[1.0, 9.0, 2.0], [8.0, 0.0, 3.0], [4.0, 5.0, 6.0]])
    rows = np.array([[0, 1], [2, 0], [1, 1]])
    np.testing.assert_array_equal(row_max(values, rows), [[9.0, 8.0], [6.0, 9.0], [8.0, 8.0]])
    np.testing.assert_array_equal(row_argmax(values, rows), [[1, 0], [2, 1], [0, 0]])


def test_a_scalar_floor_raises_the_bootstrap_of_rows_below_it():
    learner = IndependentQ(MatrixGameEnv(penalty(), rounds=2), gamma=0.5)
    values = np.array([[-10.0, -6.0, -8.0], [1.0, 2.0, 3.0]])
    batch = TransitionBatch(
        rows=np.array([0, 1]), actions=np.array([0, 0]), rewards=np.zeros(2),
        next_rows=np.array([0, 1]), terminal=np.array([False, False]),
    )  # fmt: skip
    np.testing.assert_array_equal(learner.bootstrap(values, batch, -4.0), [-2.0, 1.5])
    np.testing.assert_array_equal(learner.bootstrap(values, batch), [-3.0, 1.5])


def saved_with(path, **changes):
    """Rewrite the metadata of the learner file ``path`` with ``changes``."""
    with np.load(path) as data:
        arrays = {key: data[key] for key in data.files}
    meta = json.loads(arrays.pop("metadata").item())
    np.savez(path, metadata=np.array(json.dumps({**meta, **changes})), **arrays)


def test_a_learner_saved_before_learning_loads_as_it_was(tmp_path):
    env = MatrixGameEnv(penalty(), rounds=2)
    learner = DistributedQ(env, seed=3)  # no reward seen: the bound is +inf
    learner.save(tmp_path / "fresh.npz")
    loaded = TabularLearner.load(tmp_path / "fresh.npz", env)
    assert loaded.scalars == {"reward_low": math.inf} and loaded.budget == learner.budget
    assert loaded.p_explore == learner.p_explore == 1.0
    loaded.learn(env, episodes=5)
    learner.learn(env, episodes=5)
    np.testing.assert_array_equal(loaded.arrays["q"], learner.arrays["q"])


@pytest.mark.parametrize(
    ("scalars", "match"),
    [
        ({"reward_low": 0.0, "other": 1.0}, "scalars"),
        ({}, "scalars"),
        ({"reward_low": "low"}, r"scalars\.reward_low"),
        ({"reward_low": True}, r"scalars\.reward_low"),
    ],
)
def test_saved_scalars_must_fit_the_learner(tmp_path, scalars, match):
    env = MatrixGameEnv(penalty(), rounds=2)
    DistributedQ(env).save(tmp_path / "q.npz")
    saved_with(tmp_path / "q.npz", scalars=scalars)
    with pytest.raises(ValueError, match=match):
        TabularLearner.load(tmp_path / "q.npz", env)


def test_unknown_agents_and_bad_observations_are_named_by_what_holds_them():
    learner = IndependentQ(MatrixGameEnv(penalty()))
    with pytest.raises(ValueError, match=r"^observations: unknown agents"):
        learner.act({"agent_0": 0, "agent_9": 0})
    with pytest.raises(ValueError, match=r"^observations: expected integer"):
        learner.act({"agent_0": 0.5, "agent_1": 0})
    both = dict.fromkeys(AGENTS, 0)
    stray = Transition(both, {"agent_9": 0}, both, both, both, both)
    with pytest.raises(ValueError, match=r"^actions: unknown agents"):
        learner.update(stray)


def test_learn_shows_no_progress_bar_unless_asked(capfd):
    env = MatrixGameEnv(penalty(), rounds=2)
    IndependentQ(env, seed=0).learn(env, episodes=3)
    assert capfd.readouterr().err == ""


def test_whether_to_explore_and_what_to_take_are_drawn_apart():
    learner = IndependentQ(
        MatrixGameEnv(np.zeros((3, 5))), exploration=ConstantSchedule(0.5), seed=0
    )
    counts = np.zeros(5)
    for _ in range(4000):
        counts[learner.act({"agent_0": 0, "agent_1": 0})["agent_1"]] += 1
    # greedy is action 0; half the steps explore, each of the 5 actions uniformly
    np.testing.assert_allclose(counts / 4000, [0.6, 0.1, 0.1, 0.1, 0.1], atol=0.025)


def test_each_exploring_act_draws_two_uniforms_per_agent_and_nothing_else():
    """The seeded stream's contract: ``act`` takes whether to explore and which action from
    ``rng.random((2, n_agents))``, so the same generator state always gives the same actions."""
    learner = IndependentQ(
        MatrixGameEnv(np.zeros((3, 5))), exploration=ConstantSchedule(0.5), seed=3
    )
    reference = np.random.default_rng()
    reference.bit_generator.state = learner.rng.bit_generator.state
    for _ in range(20):
        explore, pick = reference.random((2, 2))
        expected = np.where(explore < 0.5, (pick * [3, 5]).astype(int), 0)  # 3 and 5 actions
        actions = learner.act({"agent_0": 0, "agent_1": 0})
        assert [actions["agent_0"], actions["agent_1"]] == expected.tolist()
    assert learner.rng.random() == reference.random()
    greedy = learner.act({"agent_0": 0, "agent_1": 0}, explore=False)
    assert greedy == {"agent_0": 0, "agent_1": 0} and learner.rng.random() == reference.random()
