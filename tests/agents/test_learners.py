"""The tabular learners: update rules by hand, shared-table order, acting, the learning loop,
callbacks, save / load, determinism, schedules, the registry and every bad input."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest
from gymnasium import spaces
from matrix_games import MatrixGameEnv, climbing_game, penalty, penalty_game
from memory import peak_memory

from agents.base import TabularLearner, Transition, run_episode
from agents.callbacks import Callback, CurveRecorder, StopTrainingOnReturn
from agents.fmq import FMQ
from agents.layout import FlatSpace, check_env_matches
from agents.lenient_q import LenientQ
from agents.q_learning import CooperativeQ, DistributedQ, HystereticQ, IndependentQ
from agents.registry import LEARNERS, TABULAR_LEARNERS, register_learner
from agents.schedules import (
    ConstantSchedule,
    ExponentialSchedule,
    FloorSchedule,
    LinearSchedule,
    schedule_from_dict,
)
from hexapod_envs import kafka_v0

CLASSES = [CooperativeQ, IndependentQ, DistributedQ, HystereticQ, FMQ, LenientQ]
AGENTS = ("agent_0", "agent_1")


def one_step(actions, reward, *, terminated=True, obs=0, next_obs=0) -> Transition:
    """A joint transition of the two matrix-game agents (both see ``obs`` and get ``reward``)."""
    both = dict.fromkeys(AGENTS)
    return Transition(
        {a: obs for a in both},
        dict(zip(AGENTS, actions, strict=True)),
        {a: reward for a in both},
        {a: next_obs for a in both},
        {a: terminated for a in both},
        {a: not terminated for a in both},
    )


def kafka_transitions(n: int, seed: int) -> list[Transition]:
    """``n`` transitions of Kafka under uniformly random actions."""
    env = kafka_v0.parallel_env(init="random", max_cycles=n)
    rng = np.random.default_rng(seed)
    transitions = []
    run_episode(
        env,
        lambda obs: {a: int(rng.integers(2)) for a in obs},
        seed=seed,
        on_step=lambda t, infos: transitions.append(t) or True,
    )
    return transitions


def assert_same_learner(a: TabularLearner, b: TabularLearner) -> None:
    assert a.arrays.keys() == b.arrays.keys()
    for key in a.arrays:
        np.testing.assert_array_equal(a.arrays[key], b.arrays[key])
    assert a.scalars == b.scalars
    assert a.rng.bit_generator.state == b.rng.bit_generator.state
    assert (a.num_timesteps, a.num_episodes, a.budget) == (
        b.num_timesteps,
        b.num_episodes,
        b.budget,
    )


# -- update rules, by hand ---------------------------------------------------------------------


def test_cooperative_q_keeps_the_best_reward_and_bootstraps_on_the_last_next_state():
    env = MatrixGameEnv(penalty(), rounds=2)
    learner = CooperativeQ(env, gamma=0.5)
    q0, q1 = learner.q["agent_0"], learner.q["agent_1"]
    learner.update(one_step((0, 2), -100.0, terminated=False))  # first reward taken, even < 0
    assert q0[0, 0] == -100.0 + 0.5 * 0.0 and q1[0, 2] == -100.0
    learner.update(one_step((0, 0), 10.0, terminated=False))
    assert q0[0, 0] == 10.0 + 0.5 * 0.0 and learner.tables("r_max")["agent_0"][0, 0] == 10.0
    learner.update(one_step((0, 1), 0.0, terminated=False))  # a worse reward: r_max stays
    assert learner.tables("r_max")["agent_0"][0, 0] == 10.0
    assert q0[0, 0] == 10.0 + 0.5 * 10.0  # bootstraps on max Q(s') = Q(s, a) itself
    learner.update(one_step((0, 1), 0.0, terminated=True))  # no bootstrap through termination
    assert q0[0, 0] == 10.0
    assert np.isneginf(learner.tables("r_max")["agent_0"][0, 2])  # never tried


def test_independent_q_is_standard_q_learning():
    env = MatrixGameEnv(penalty(), rounds=3)
    learner = IndependentQ(env, gamma=0.9, alpha=0.5, initial_value=1.0)
    learner.update(one_step((1, 1), 2.0, terminated=False))
    target = 2.0 + 0.9 * 1.0
    assert learner.q["agent_0"][0, 1] == pytest.approx(1.0 + 0.5 * (target - 1.0))
    learner.update(one_step((1, 1), 2.0, terminated=True))
    q = 1.0 + 0.5 * (target - 1.0)
    assert learner.q["agent_0"][0, 1] == pytest.approx(q + 0.5 * (2.0 - q))
    assert learner.q["agent_0"][0, 0] == 1.0


def test_hysteretic_q_learns_slowly_from_bad_news():
    env = penalty_game()
    learner = HystereticQ(env, alpha=0.5, beta=0.1)
    learner.update(one_step((0, 0), 10.0))
    assert learner.q["agent_0"][0, 0] == pytest.approx(5.0)
    learner.update(one_step((0, 2), -100.0))
    assert learner.q["agent_0"][0, 0] == pytest.approx(5.0 + 0.1 * (-105.0))


def test_distributed_q_is_optimistic_and_changes_its_policy_only_on_strict_improvement():
    env = climbing_game()
    learner = DistributedQ(env)
    policy = learner.tables("policy")["agent_1"]
    learner.update(one_step((1, 2), 6.0))
    assert learner.q["agent_1"][0, 2] == 6.0 and policy[0] == 2
    learner.update(one_step((1, 1), 6.0))  # as good, not better: the policy stays
    assert learner.q["agent_1"][0, 1] == 6.0 and policy[0] == 2
    learner.update(one_step((1, 1), -30.0))  # the max update never lowers Q
    assert learner.q["agent_1"][0, 1] == 6.0
    learner.update(one_step((0, 0), 11.0))
    assert policy[0] == 0 and learner.act({"agent_1": 0}, explore=False) == {"agent_1": 0}
    assert learner.greedy_controller().tables["agent_1"][0] == 0


def test_distributed_q_values_unvisited_next_states_at_the_reward_bound():
    env = MatrixGameEnv(penalty(), rounds=2, observation="last")
    learner = DistributedQ(env, gamma=0.5)  # reward_min=None: the smallest reward seen
    learner.update(one_step((0, 2), -100.0, terminated=False, obs=[3, 3], next_obs=[0, 2]))
    low = -100.0 / (1 - 0.5)
    assert learner.q["agent_0"][15, 0] == pytest.approx(-100.0 + 0.5 * low)
    bounded = DistributedQ(env, gamma=0.5, reward_min=0.0)  # Lauer & Riedmiller's Q0 = 0
    with pytest.raises(ValueError, match="reward_min"):
        bounded.update(one_step((0, 2), -100.0, terminated=False, obs=[3, 3], next_obs=[0, 2]))
    bounded.update(one_step((0, 0), 10.0, terminated=False, obs=[3, 3], next_obs=[0, 0]))
    assert bounded.q["agent_0"][15, 0] == 10.0


def test_a_truncation_bootstraps_and_a_termination_does_not():
    env = MatrixGameEnv(penalty(), rounds=2, observation="last")
    for cls in CLASSES:
        learner = cls(env, gamma=0.5)
        learner.update(one_step((0, 0), 10.0, terminated=True, obs=[0, 0], next_obs=[0, 0]))
        first = learner.q["agent_0"][0, 0]
        learner.update(one_step((0, 0), 10.0, terminated=False, obs=[0, 0], next_obs=[0, 0]))
        assert learner.q["agent_0"][0, 0] > first, cls.name


def test_agents_sharing_a_table_update_it_in_agent_order():
    env = penalty_game()
    learner = IndependentQ(env, alpha=0.5, share=dict.fromkeys(AGENTS, "both"))
    learner.update(one_step((0, 0), 10.0))  # agent_0 then agent_1 on the same entry
    assert learner.q["both"][0, 0] == pytest.approx(5.0 + 0.5 * (10.0 - 5.0))
    # agent_1 bootstraps on the row agent_0 has just written (rows 0 and 5 of MultiDiscrete [4, 4])
    env = MatrixGameEnv(penalty(), rounds=2, observation="last")
    learner = IndependentQ(env, alpha=0.5, gamma=0.5, share=dict.fromkeys(AGENTS, "both"))
    first, second = np.array([0, 0]), np.array([1, 1])
    learner.update(
        Transition(
            {"agent_0": first, "agent_1": second},
            {"agent_0": 0, "agent_1": 0},
            {"agent_0": 10.0, "agent_1": 0.0},
            {"agent_0": second, "agent_1": first},
            dict.fromkeys(AGENTS, False),
            dict.fromkeys(AGENTS, True),
        )
    )
    assert learner.q["both"][0, 0] == 5.0 and learner.q["both"][5, 0] == 0.5 * 0.5 * 5.0


@pytest.mark.parametrize("cls", CLASSES)
def test_a_joint_update_equals_updating_agent_by_agent_in_order(cls):
    env = kafka_v0.parallel_env()
    joint, single = cls(env, share="roles", seed=0), cls(env, share="roles", seed=0)
    for transition in kafka_transitions(300, seed=3):
        joint.update(transition)
        for agent in env.possible_agents:
            single.update(Transition(*({agent: part[agent]} for part in transition)))
    assert_same_learner(joint, single)


# -- acting ------------------------------------------------------------------------------------


@pytest.mark.parametrize("cls", CLASSES)
def test_greedy_acting_is_the_greedy_controller_and_ties_go_to_the_lowest_action(cls):
    env = kafka_v0.parallel_env(init="random")
    learner = cls(env, share="roles", seed=1)
    fresh = learner.greedy_controller()
    assert all((table == 0).all() for table in fresh.tables.values())
    learner.learn(env, episodes=30)
    controller = learner.greedy_controller()
    for transition in kafka_transitions(200, seed=4):
        obs = transition.observations
        assert learner.act(obs, explore=False) == controller.act(obs)
    if cls not in (DistributedQ, FMQ):  # they act on a policy table and on Q + heuristic
        for key, table in controller.tables.items():
            np.testing.assert_array_equal(table, np.argmax(learner.q[key], axis=1))


def test_exploration_draws_uniform_actions_per_agent():
    env = MatrixGameEnv(np.zeros((3, 5)))
    learner = IndependentQ(env, exploration=ConstantSchedule(1.0), seed=0)
    counts = np.zeros((2, 5))
    for _ in range(3000):
        actions = learner.act({"agent_0": 0, "agent_1": 0})
        counts[0, actions["agent_0"]] += 1
        counts[1, actions["agent_1"]] += 1
    assert counts[0, 3:].sum() == 0  # agent_0 has 3 actions: padding is never drawn
    np.testing.assert_allclose(counts[0, :3] / 3000, 1 / 3, atol=0.04)
    np.testing.assert_allclose(counts[1] / 3000, 1 / 5, atol=0.04)
    greedy = IndependentQ(env, exploration=ConstantSchedule(0.0), seed=0)
    assert all(greedy.act({"agent_0": 0, "agent_1": 0}) == {"agent_0": 0, "agent_1": 0}
               for _ in range(50))  # fmt: skip


def test_unequal_action_spaces_are_padded_out_of_reach():
    env = MatrixGameEnv(np.array([[0.0, 0, 0, 0, 1]]))  # agent_0: 1 action, agent_1: 5
    for cls in CLASSES:
        learner = cls(env, seed=0, exploration=LinearSchedule(1.0, 0.0))
        learner.learn(env, episodes=200)
        assert learner.q["agent_0"].shape == (1, 1) and learner.q["agent_1"].shape == (1, 5)
        assert learner.greedy_controller().act({"agent_0": 0, "agent_1": 0}) == {
            "agent_0": 0,
            "agent_1": 4,
        }, cls.name


def test_flat_indices_agree_with_flatspace_over_the_whole_space():
    env = MatrixGameEnv(np.zeros((2, 3)), observation="last")  # MultiDiscrete([3, 4])
    learner = CooperativeQ(env)
    space = FlatSpace.of(env.observation_space("agent_1"), "obs")
    values = [np.array([i, j]) for i in range(3) for j in range(4)]
    for value in values:
        obs = {"agent_0": value, "agent_1": value}
        flat = learner.layout.flat(list(AGENTS), obs, "obs", "observations")
        assert flat.tolist() == [int(space.index(value))] * 2
    assert sorted(int(space.index(v)) for v in values) == list(range(12))


# -- the learning loop -------------------------------------------------------------------------


class Counter(Callback):
    def __init__(self, stop_after: int | None = None) -> None:
        self.calls = {"start": 0, "step": 0, "episode": 0, "end": 0}
        self.stop_after = stop_after

    def on_training_start(self) -> None:
        self.calls["start"] += 1
        self.budget = self.learner.budget

    def on_step(self, transition, infos) -> bool:
        self.calls["step"] += 1
        return self.stop_after is None or self.calls["step"] < self.stop_after

    def on_episode_end(self, episode) -> bool:
        self.calls["episode"] += 1
        return True

    def on_training_end(self) -> None:
        self.calls["end"] += 1


def test_learn_runs_the_budget_and_calls_every_hook():
    env = kafka_v0.parallel_env()
    learner = CooperativeQ(env, share="roles", seed=0)
    counter = Counter()
    learner.learn(env, episodes=7, callbacks=counter)
    assert counter.calls == {"start": 1, "step": 70, "episode": 7, "end": 1}
    assert counter.budget.unit == "episodes" and counter.budget.total == 7
    assert (learner.num_episodes, learner.num_timesteps) == (7, 70)
    learner.learn(env, steps=25, callbacks=[counter])  # stops mid-episode; counters accumulate
    assert (learner.num_episodes, learner.num_timesteps) == (9, 95)
    assert learner.p_explore == 0.0  # the linear schedule spent


def test_callbacks_stop_training():
    env = kafka_v0.parallel_env()
    learner = IndependentQ(env, seed=0)
    counter = Counter(stop_after=13)
    learner.learn(env, episodes=100, callbacks=[counter, Counter()])
    assert learner.num_timesteps == 13 and counter.calls["end"] == 1
    stop = StopTrainingOnReturn(threshold=-1e9, window=3)
    learner.learn(env, episodes=100, callbacks=stop)
    assert len(stop.returns) == 3 and learner.num_episodes == 1 + 3


def test_progress_bar(capsys):
    env = climbing_game()
    learner = DistributedQ(env, seed=0).learn(env, episodes=20, progress_bar=True)
    assert learner.num_episodes == 20
    assert "20/20" in capsys.readouterr().err


def test_curve_recorder_follows_the_run():
    env = kafka_v0.parallel_env()
    recorder = CurveRecorder()
    learner = CooperativeQ(env, share="roles", seed=2)
    learner.learn(env, steps=200, callbacks=recorder)
    curves = recorder.arrays()
    assert curves["step_reward"].shape == (200,) and curves["episode_return"].shape == (20,)
    np.testing.assert_allclose(curves["step_p_explore"], 1 - np.arange(200) / 200)
    episode_sums = np.bincount(curves["step_episode"], weights=curves["step_reward"])
    np.testing.assert_allclose(episode_sums, curves["episode_return"])
    run = curves["run_odometer"]
    assert np.all(np.diff(run) >= 0)  # the odometer counts distance only
    ends = curves["step_odometer"][9::10]
    assert run[-1] == pytest.approx(ends.sum())


def test_reset_options_reach_every_episode():
    env = kafka_v0.parallel_env()
    first = []

    class FirstObservations(Callback):
        def on_step(self, transition, infos) -> bool:
            if self.learner.num_timesteps % 10 == 0:
                first.append(transition.observations["R2"].tolist())
            return True

    learner = IndependentQ(env, share="roles", seed=0)
    learner.learn(env, episodes=5, callbacks=FirstObservations(), reset_options={"init": "AAAAAA"})
    assert first == [[0] * 6] * 5


def test_index_and_multidiscrete_observations_learn_the_same_tables():
    # the "index" observation is the multidiscrete one in mixed radix, self most significant
    for cls in CLASSES:
        tables = []
        for obs_type in ("multidiscrete", "index"):
            env = kafka_v0.parallel_env(obs_type=obs_type, p_fail=0.1)
            tables.append(cls(env, share="roles", seed=3).learn(env, episodes=20).arrays)
        for key in tables[0]:
            np.testing.assert_array_equal(tables[0][key], tables[1][key])


def test_same_seed_same_tables_and_different_seeds_differ():
    env = kafka_v0.parallel_env(p_fail=0.1)
    for cls in CLASSES:
        a = cls(env, share="roles", seed=5).learn(env, episodes=40)
        b = cls(env, share="roles", seed=5).learn(env, episodes=40)
        c = cls(env, share="roles", seed=6).learn(env, episodes=40)
        assert_same_learner(a, b)
        assert not np.array_equal(a.arrays["q"], c.arrays["q"]), cls.name


def test_a_reseeded_learner_is_the_constructors_and_leaves_the_original_alone():
    env = kafka_v0.parallel_env(p_fail=0.1)
    for cls in CLASSES:
        original = cls(env, share="roles", seed=5, gamma=0.7).learn(env, episodes=5)
        trained = {key: array.copy() for key, array in original.arrays.items()}
        reseeded = original.reseeded(6)
        fresh = cls(env, share="roles", seed=6, gamma=0.7)
        assert type(reseeded) is cls and reseeded.hyperparameters() == fresh.hyperparameters()
        assert_same_learner(reseeded, fresh)
        assert_same_learner(reseeded.learn(env, episodes=30), fresh.learn(env, episodes=30))
        for key, array in trained.items():  # learning the copy left the original's arrays
            np.testing.assert_array_equal(original.arrays[key], array)
        assert original.seed == 5 and original.num_episodes == 5
    with pytest.raises(ValueError, match="seed: expected None or an integer >= 0, got -1"):
        CooperativeQ(env).reseeded(-1)


# -- save / load -------------------------------------------------------------------------------


@pytest.mark.parametrize("cls", CLASSES)
def test_save_load_round_trip_acts_and_continues_identically(cls, tmp_path):
    env = kafka_v0.parallel_env(p_fail=0.05)
    learner = cls(env, share="roles", seed=11, exploration=FloorSchedule(LinearSchedule(), 0.1))
    learner.learn(env, steps=155)  # stops mid-episode and mid-schedule
    learner.save(tmp_path / "learner.npz")
    assert [p.name for p in tmp_path.iterdir()] == ["learner.npz"]  # no temporary left
    loaded = TabularLearner.load(tmp_path / "learner.npz", env)
    assert type(loaded) is cls and loaded.hyperparameters() == learner.hyperparameters()
    assert loaded.exploration == learner.exploration
    assert_same_learner(learner, loaded)
    assert loaded.p_explore == learner.p_explore
    for transition in kafka_transitions(50, seed=9):  # the same exploratory actions
        assert loaded.act(transition.observations) == learner.act(transition.observations)
    learner.learn(env, episodes=20)
    loaded.learn(env, episodes=20)
    assert_same_learner(learner, loaded)


def test_load_checks_what_it_reads(tmp_path):
    env = kafka_v0.parallel_env()
    path = tmp_path / "q.npz"
    CooperativeQ(env, share="roles").save(path)
    with pytest.raises(ValueError, match="'cooperative_q' learner, not a 'independent_q'"):
        IndependentQ.load(path, env)
    with pytest.raises(ValueError, match="share"):  # the roles do not fit the env
        CooperativeQ.load(path, climbing_game())
    with pytest.raises(ValueError, match="tables"):
        CooperativeQ.load(path, kafka_v0.parallel_env(coupling="sparse"))
    with np.load(path) as data:
        arrays = {key: data[key] for key in data.files}
    meta = json.loads(arrays.pop("metadata").item())
    np.savez(tmp_path / "v2.npz", metadata=np.array(json.dumps({**meta, "version": 2})), **arrays)
    with pytest.raises(ValueError, match="format version 1"):
        TabularLearner.load(tmp_path / "v2.npz", env)
    np.savez(tmp_path / "short.npz", metadata=np.array(json.dumps(meta)), q=arrays["q"])
    with pytest.raises(ValueError, match="r_max"):
        TabularLearner.load(tmp_path / "short.npz", env)
    np.savez(tmp_path / "none.npz", q=arrays["q"])
    with pytest.raises(ValueError, match="no metadata"):
        TabularLearner.load(tmp_path / "none.npz", env)


# -- bad input ---------------------------------------------------------------------------------

BAD_HYPERPARAMETERS = [
    (cls, name, value)
    for cls in CLASSES
    for name, value in [
        ("gamma", -0.1),
        ("gamma", 1.0),
        ("gamma", math.nan),
        ("gamma", "0.9"),
        ("gamma", True),
        ("seed", -1),
        ("seed", 1.5),
        ("seed", True),
        ("exploration", 0.1),
    ]
] + [
    (IndependentQ, "alpha", 0.0),
    (IndependentQ, "alpha", 1.5),
    (IndependentQ, "initial_value", math.inf),
    (CooperativeQ, "initial_value", math.nan),
    (CooperativeQ, "initial_value", None),
    (HystereticQ, "alpha", -0.1),
    (HystereticQ, "beta", 0.1),  # not below alpha = 0.1
    (HystereticQ, "beta", -0.01),
    (DistributedQ, "reward_min", math.inf),
    (DistributedQ, "reward_min", math.nan),
    (DistributedQ, "reward_min", "low"),
    (FMQ, "alpha", 0.0),
    (FMQ, "weight", -1.0),
    (FMQ, "weight", math.inf),
    (LenientQ, "alpha", 1.5),
    (LenientQ, "max_temperature", 0.0),
    (LenientQ, "decay", 0.0),
    (LenientQ, "decay", 1.01),
    (LenientQ, "lenience", -1.0),
    (LenientQ, "initial_value", math.nan),
]


@pytest.mark.parametrize(("cls", "name", "value"), BAD_HYPERPARAMETERS)
def test_bad_hyperparameters_are_refused_by_name(cls, name, value):
    with pytest.raises(ValueError, match=rf"^{name}: .*got {value!r}"):
        cls(climbing_game(), **{name: value})


@pytest.mark.parametrize(
    ("make", "message"),
    [
        (lambda: LinearSchedule(start=1.5), "start"),
        (lambda: LinearSchedule(end=-0.1), "end"),
        (lambda: LinearSchedule(fraction=0.0), "fraction"),
        (lambda: ConstantSchedule(math.nan), "p"),
        (lambda: ExponentialSchedule(end=0.0), "end"),
        (lambda: FloorSchedule(floor=2.0), "floor"),
        (lambda: FloorSchedule(schedule=0.5), "schedule"),
        (lambda: schedule_from_dict({"kind": "cosine"}), "schedule kind"),
    ],
)
def test_bad_schedules_are_refused(make, message):
    with pytest.raises(ValueError, match=f"^{message}: "):
        make()


def test_unsupported_spaces_and_bad_share():
    with pytest.raises(ValueError, match="Discrete or 1-D MultiDiscrete"):
        CooperativeQ(MatrixGameEnv(penalty(), observation="box"))
    with pytest.raises(ValueError, match="observation space of L1: tabular learners need"):
        DistributedQ(kafka_v0.parallel_env(obs_type="onehot"))
    with pytest.raises(ValueError, match="share: 'roles' needs"):
        CooperativeQ(climbing_game(), share="roles")
    with pytest.raises(ValueError, match="missing"):
        CooperativeQ(climbing_game(), share={"agent_0": "t"})
    with pytest.raises(ValueError, match="sizes differ"):
        CooperativeQ(MatrixGameEnv(np.zeros((2, 3))), share=dict.fromkeys(AGENTS, "t"))
    with pytest.raises(ValueError, match="share: expected"):
        CooperativeQ(climbing_game(), share="all")


def test_a_rule_without_its_arrays_or_update_cannot_be_made():
    assert TabularLearner.__abstractmethods__ == {"initial_arrays", "update_batch"}

    class NoUpdate(TabularLearner):
        def initial_arrays(self):
            return {"q": self.value_array(0.0)}

    with pytest.raises(TypeError, match="update_batch"):
        NoUpdate(climbing_game())


def test_an_env_of_other_agents_or_spaces_is_refused_naming_both():
    """check_env_matches: the one check of the tabular learners and the DQN baselines."""
    learner = CooperativeQ(climbing_game())
    check_env_matches(learner.layout, climbing_game())
    for other in (MatrixGameEnv(np.zeros((2, 3))), kafka_v0.parallel_env()):
        with pytest.raises(ValueError, match=r"env: its agents or spaces differ .*\(agents \["):
            check_env_matches(learner.layout, other)


def test_bad_learn_calls():
    env = climbing_game()
    learner = CooperativeQ(env)
    for kwargs in [{}, {"episodes": 2, "steps": 2}]:
        with pytest.raises(ValueError, match="exactly one of episodes or steps"):
            learner.learn(env, **kwargs)
    for kwargs in [{"episodes": 0}, {"steps": 2.5}, {"steps": True}]:
        with pytest.raises(ValueError, match="expected an integer >= 1"):
            learner.learn(env, **kwargs)
    with pytest.raises(ValueError, match="env: its agents or spaces differ"):
        learner.learn(MatrixGameEnv(np.zeros((2, 3))), episodes=1)
    with pytest.raises(ValueError, match="callbacks"):
        learner.learn(env, episodes=1, callbacks=[print])
    with pytest.raises(ValueError, match="progress_bar"):
        learner.learn(env, episodes=1, progress_bar="yes")


@pytest.mark.parametrize(
    ("transition", "message"),
    [
        (one_step((0, 3), 1.0), "actions: values outside"),
        (one_step((0, 1.0), 1.0), "actions: expected integer"),
        (one_step((0, 1), 1.0, obs=1), "observations: values outside"),
        (one_step((0, 1), 1.0, next_obs=-1), "next_observations: values outside"),
        (one_step((0, 1), math.nan), "finite rewards"),
        (one_step((0, 1), 1.0)._replace(actions={"agent_2": 0}), "unknown agents"),
        (one_step((0, 1), 1.0)._replace(rewards={"agent_0": 1.0}), "rewards: missing"),
    ],
)
def test_bad_transitions_are_refused(transition, message):
    learner = IndependentQ(climbing_game())
    with pytest.raises(ValueError, match=message):
        learner.update(transition)
    assert (learner.q["agent_0"] == 0).all() and (learner.q["agent_1"] == 0).all()


def test_bad_observations_in_act():
    learner = CooperativeQ(kafka_v0.parallel_env())
    with pytest.raises(ValueError, match="unknown agents"):
        learner.act({"L4": np.zeros(6, dtype=np.int64)})
    with pytest.raises(ValueError, match="expected integer elements"):
        learner.act({"L1": np.zeros(5, dtype=np.int64)})
    with pytest.raises(ValueError, match="values outside"):
        learner.act({"L1": np.array([0, 0, 0, 0, 0, 3])})
    with pytest.raises(ValueError, match="name"):
        learner.tables("policy")


# -- schedules ---------------------------------------------------------------------------------


def test_schedules():
    progress = np.linspace(0, 1, 11)
    linear = LinearSchedule(0.8, 0.2, fraction=0.5)
    np.testing.assert_allclose(
        [linear(p) for p in progress], np.r_[np.linspace(0.8, 0.2, 6), [0.2] * 5]
    )
    exponential = ExponentialSchedule(1.0, 0.01)
    assert exponential(0) == 1.0 and exponential(1) == pytest.approx(0.01)
    assert exponential(0.5) == pytest.approx(0.1)
    floor = FloorSchedule(LinearSchedule(), 0.1)
    assert floor(0) == 1.0 and floor(0.95) == 0.1 and floor(2.0) == 0.1
    for schedule in (linear, exponential, floor, ConstantSchedule(0.3)):
        assert schedule_from_dict(json.loads(json.dumps(schedule.to_dict()))) == schedule


# -- the registry ------------------------------------------------------------------------------


class ConstantLearner:
    """A third-party learner from outside the package: always action 0, learns nothing."""

    def __init__(self, env, *, share=None, seed=None, action: int = 0):
        from agents.layout import TableLayout

        self.layout = TableLayout.from_env(env, share)
        self.action = action
        self.episodes = 0

    def act(self, observations, explore=True):
        return dict.fromkeys(observations, self.action)

    def learn(self, env, episodes=None, steps=None, callbacks=None, progress_bar=False,
              reset_options=None):  # fmt: skip
        for _ in range(episodes):
            run_episode(env, self.act)
            self.episodes += 1
        return self

    def greedy_controller(self):
        from agents.controller import LookupTableController

        return LookupTableController(
            self.layout,
            {
                key: np.full(self.layout.table_shape(key)[0], self.action)
                for key in self.layout.tables
            },
        )

    def save(self, path):
        raise NotImplementedError

    @classmethod
    def load(cls, path, env):
        raise NotImplementedError


def test_a_third_party_learner_registers_and_runs_like_the_others(monkeypatch):
    monkeypatch.setitem(LEARNERS, "dummy", None)  # restored after the test
    del LEARNERS["dummy"]
    register_learner("dummy", ConstantLearner)
    assert set(TABULAR_LEARNERS) <= set(LEARNERS)
    returns = {}
    for name in ["dummy", *TABULAR_LEARNERS]:  # the same benchmark loop for every learner
        env = penalty_game()
        learner = LEARNERS[name](env, share=None, seed=0)
        learner.learn(env, episodes=50)
        returns[name] = run_episode(env, learner.greedy_controller().act, seed=0).team_return
    assert returns["dummy"] == 10.0  # (a, a)
    assert returns["distributed_q"] == 10.0  # an optimum, found in 50 episodes
    assert set(returns) == {"dummy", *TABULAR_LEARNERS}


def test_register_learner_refuses_bad_entries(monkeypatch):
    monkeypatch.setitem(LEARNERS, "cooperative_q", CooperativeQ)
    with pytest.raises(ValueError, match="already registered"):
        register_learner("cooperative_q", IndependentQ)
    register_learner("cooperative_q", IndependentQ, replace=True)
    assert LEARNERS["cooperative_q"] is IndependentQ
    with pytest.raises(ValueError, match="lacks the learner methods"):
        register_learner("broken", type("Broken", (), {"learn": lambda self: None}))
    with pytest.raises(ValueError, match="name"):
        register_learner("", CooperativeQ)
    with pytest.raises(ValueError, match="cls"):
        register_learner("instance", CooperativeQ(climbing_game()))
    for entry in ("agents.q_learning", "agents.q_learning:", ":CooperativeQ", "a:b:c"):
        with pytest.raises(ValueError, match="'module:Class'"):
            register_learner("entry", entry)


@pytest.fixture
def registry():
    """The learner registry, restored after the test."""
    saved = LEARNERS.snapshot()
    yield LEARNERS
    LEARNERS.restore(saved)


def test_an_entry_point_is_imported_and_checked_at_its_first_lookup(registry):
    register_learner("lazy", "agents.q_learning:HystereticQ")
    assert LEARNERS.entry("lazy") == "agents.q_learning:HystereticQ"
    assert LEARNERS["lazy"] is HystereticQ and LEARNERS.entry("lazy") is HystereticQ
    with pytest.raises(ValueError, match="already registered to HystereticQ"):
        register_learner("lazy", "agents.q_learning:CooperativeQ")
    register_learner("missing", "agents.q_learning:NoSuchLearner")
    with pytest.raises(ValueError, match="has no class 'NoSuchLearner'"):
        LEARNERS["missing"]
    register_learner("not_a_learner", "agents.layout:TableLayout")
    with pytest.raises(ValueError, match="lacks the learner methods"):
        LEARNERS["not_a_learner"]


def test_spaces_are_read_from_the_env_not_its_type():
    env = climbing_game()
    env._observations = dict.fromkeys(AGENTS, spaces.MultiDiscrete([[2, 2]]))  # 2-D nvec
    with pytest.raises(ValueError, match="1-D MultiDiscrete"):
        IndependentQ(env)


def test_importing_the_learners_and_the_command_does_not_import_torch():
    code = "import sys, agents, benchmarks.cli; print('torch' in sys.modules)"
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == "False"


def saved_learner(tmp_path) -> tuple[dict, dict, object]:
    """The metadata and arrays of a saved Kafka cooperative_q learner (and its env)."""
    env = kafka_v0.parallel_env()
    path = tmp_path / "q.npz"
    CooperativeQ(env, share="roles", seed=1).learn(env, episodes=3).save(path)
    with np.load(path) as data:
        arrays = {key: data[key] for key in data.files}
    return json.loads(arrays.pop("metadata").item()), arrays, env


@pytest.mark.parametrize(
    ("content", "message"),
    [
        (b"", "not a tabular learner file"),
        (b"PK\x03\x04 truncated zip", "not a tabular learner file"),
        (b"\x93NUMPY not an archive", "not a tabular learner file"),
        (b"just text", "not a tabular learner file"),
    ],
)
def test_a_file_that_is_no_learner_is_a_value_error_naming_it(tmp_path, content, message):
    path = tmp_path / "bad.npz"
    path.write_bytes(content)
    with pytest.raises(ValueError, match=rf"bad.npz: {message}"):
        TabularLearner.load(path, kafka_v0.parallel_env())


def test_a_truncated_learner_file_is_a_value_error_naming_it(tmp_path):
    env = kafka_v0.parallel_env()
    path = tmp_path / "q.npz"
    CooperativeQ(env, share="roles").save(path)
    data = path.read_bytes()
    for cut in (len(data) // 2, len(data) - 10, 30):
        path.write_bytes(data[:cut])
        with pytest.raises(ValueError, match=r"q\.npz: not a tabular learner file"):
            TabularLearner.load(path, env)


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (lambda m: m.update(num_timesteps="a"), "num_timesteps: expected an integer >= 0"),
        (lambda m: m.update(num_episodes=-1), "num_episodes: expected an integer >= 0"),
        (lambda m: m.update(budget=["steps", 10, 11]), "budget elapsed"),
        (lambda m: m.update(budget="steps"), "budget: expected"),
        (lambda m: m.update(budget=["hours", 1, 0]), "budget unit"),
        (lambda m: m.update(scalars=[1]), "scalars"),
        (lambda m: m.update(rng={"bit_generator": "MT19937"}), "rng: expected a saved PCG64 state"),
        (lambda m: m.update(rng=5), "rng: expected a saved PCG64 state"),
        (lambda m: m["rng"]["state"].update(state="x"), "state"),
        (lambda m: m.update(hyperparameters={"gama": 0.9}), "hyperparameters: unknown key"),
        (lambda m: m.update(hyperparameters={"gamma": 2**70}), "gamma"),
        (lambda m: m.update(exploration=None), "exploration"),
        (lambda m: m.update(groups=None), "groups: expected"),
        (lambda m: m.update(seed=-3), "seed"),
        (lambda m: m.pop("tables"), "missing 'tables'"),
        (lambda m: m.update(learner=7), "learner"),
    ],
)
def test_every_malformed_learner_file_is_a_value_error_naming_it(tmp_path, change, message):
    meta, arrays, env = saved_learner(tmp_path)
    change(meta)
    path = tmp_path / "bad.npz"
    np.savez(path, metadata=np.array(json.dumps(meta)), **arrays)
    with pytest.raises(ValueError, match=rf"bad.npz: .*{message}"):
        TabularLearner.load(path, env)


def test_a_learner_file_never_unpickles(tmp_path):
    meta, arrays, env = saved_learner(tmp_path)
    path = tmp_path / "pickled.npz"
    np.savez(
        path, metadata=np.array(json.dumps(meta)), q=np.array([object()]), r_max=arrays["r_max"]
    )
    with pytest.raises(ValueError, match=r"pickled\.npz: not a tabular learner file"):
        TabularLearner.load(path, env)


@pytest.mark.parametrize(
    ("fill", "entry"), [(np.nan, "q"), (np.inf, "q"), (-np.inf, "q"), (np.nan, "r_max")]
)
def test_a_learner_file_of_non_finite_values_is_refused_naming_the_entry(tmp_path, fill, entry):
    meta, arrays, env = saved_learner(tmp_path)
    arrays[entry] = np.full_like(arrays[entry], fill)
    path = tmp_path / "bad.npz"
    np.savez(path, metadata=np.array(json.dumps(meta)), **arrays)
    with pytest.raises(ValueError, match=rf"bad\.npz: entry '{entry}': holds NaN or infinite"):
        TabularLearner.load(path, env)


def test_minus_infinity_loads_where_the_learner_starts_with_it(tmp_path):
    env = kafka_v0.parallel_env()
    path = tmp_path / "q.npz"
    learner = DistributedQ(env, share="roles", seed=1)
    assert np.isneginf(learner.arrays["q"]).all()
    learner.learn(env, episodes=2).save(path)
    loaded = TabularLearner.load(path, env)
    assert np.isneginf(loaded.arrays["q"]).any()
    assert all(np.array_equal(loaded.arrays[k], learner.arrays[k]) for k in learner.arrays)


def test_a_learner_file_reads_only_its_tables(tmp_path):
    meta, arrays, env = saved_learner(tmp_path)
    path = tmp_path / "extra.npz"
    junk = np.zeros(2**24, np.uint8)  # 16 MiB, deflated to 16 KiB
    np.savez_compressed(path, metadata=np.array(json.dumps(meta)), junk=junk, **arrays)
    with peak_memory() as peak:
        loaded = TabularLearner.load(path, env)
    assert np.array_equal(loaded.arrays["q"], arrays["q"])
    assert peak.bytes < 2**22  # the tables and the learner, not the junk
