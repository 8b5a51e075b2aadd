"""The SB3 adapter (truncation, termination, seeding, per-env infos) and the DQN baselines."""

from __future__ import annotations

import functools
import json
import zipfile

import numpy as np
import pytest
import torch
from gymnasium.wrappers import TimeLimit
from memory import peak_memory
from stable_baselines3.common.vec_env import DummyVecEnv, VecCheckNan
from vec_rollouts import assert_a_seed_fixes_the_trajectories, vec_rollout
from zips import rezipped

from agents.base import run_episode
from agents.callbacks import Callback
from agents.dqn import CentralDQN, DQNBaseline, SharedDQN
from agents.registry import LEARNERS
from agents.sb3_adapter import CentralVecEnv, LegFeatures, LegVecEnv
from hexapod_envs import cruse_v0, kafka_v0
from hexapod_envs.central import HexapodCentralEnv
from hexapod_envs.config import HexapodConfig
from hexapod_envs.model import HexapodModel
from hexapod_envs.observations import observe
from hexapod_envs.presets import PRESETS
from hexapod_envs.vector import HexapodBatchEnv

KAFKA = PRESETS["Kafka"]
NOISY = {**PRESETS["HexapodGait"].kwargs, "p_fail": 0.2, "slip_std": 0.1, "init": "random"}
ADVANCE = 2**6 - 1  # the joint action "every leg advances" (cyclic basis, 6 legs)


def kafka_options(**changes) -> dict:
    return {**KAFKA.kwargs, **changes}


def step_all(venv, actions):
    venv.step_async(np.asarray(actions))
    return venv.step_wait()


# -- the adapter ---------------------------------------------------------------------------------
@pytest.mark.parametrize("terminate_on_fall", [False, True])
def test_central_view_matches_sb3_dummy_vec_env(terminate_on_fall):
    """SB3's own DummyVecEnv over the Gymnasium central env is the reference (Kafka is
    deterministic, so its per-env seeds do not matter)."""
    options = kafka_options(terminate_on_fall=terminate_on_fall)
    ours = CentralVecEnv(3, KAFKA.max_cycles, options)
    reference = DummyVecEnv(
        [lambda: TimeLimit(HexapodCentralEnv(**options), KAFKA.max_cycles) for _ in range(3)]
    )
    np.testing.assert_array_equal(ours.reset(), reference.reset())
    rng = np.random.default_rng(0)
    ended = {"truncated": 0, "terminated": 0}
    for _ in range(150):  # mostly standing still (which never falls), so some episodes last
        actions = np.where(rng.random(3) < 0.9, 0, rng.integers(0, 64, size=3))
        obs, rewards, dones, infos = ours.step(actions)
        ref_obs, ref_rewards, ref_dones, ref_infos = reference.step(actions)
        np.testing.assert_array_equal(obs, ref_obs)
        np.testing.assert_array_equal(rewards, ref_rewards)
        np.testing.assert_array_equal(dones, ref_dones)
        for info, ref in zip(infos, ref_infos, strict=True):
            assert info["TimeLimit.truncated"] == ref["TimeLimit.truncated"]
            assert ("terminal_observation" in info) == ("terminal_observation" in ref)
            if "terminal_observation" in ref:
                np.testing.assert_array_equal(
                    info["terminal_observation"], ref["terminal_observation"]
                )
                ended["truncated" if ref["TimeLimit.truncated"] else "terminated"] += 1
    assert ended["truncated"] > 0
    assert (ended["terminated"] > 0) == terminate_on_fall


def test_time_limit_truncates_with_the_last_observation():
    venv = CentralVecEnv(2, KAFKA.max_cycles, kafka_options())
    start = venv.reset()
    model = venv.model
    zones, expected = start.copy(), 0.0
    for t in range(1, KAFKA.max_cycles + 1):
        obs, rewards, dones, infos = step_all(venv, [ADVANCE, ADVANCE])
        state = model.encode_state(zones)
        reward = model.tables.clicks[state, ADVANCE] - 12.0 * model.tables.fallen[state, ADVANCE]
        np.testing.assert_allclose(rewards, reward, rtol=1e-6)
        expected += reward
        zones = model.decode_state(model.tables.next_state[state, ADVANCE])
        if t < KAFKA.max_cycles:
            assert not dones.any()
            assert all(
                "terminal_observation" not in i and not i["TimeLimit.truncated"] for i in infos
            )
            np.testing.assert_array_equal(obs, zones)
    assert dones.all()
    np.testing.assert_array_equal(obs, start)  # the next episode has begun
    for robot, info in enumerate(infos):
        assert info["TimeLimit.truncated"] is True
        np.testing.assert_array_equal(info["terminal_observation"], zones[robot])
        assert info["episode"]["l"] == 10
        assert info["episode"]["r"] == pytest.approx(expected[robot])


@pytest.mark.parametrize("at_time_limit", [False, True])
def test_termination_is_not_a_truncation(at_time_limit):
    """A fall with terminate_on_fall ends the episode as a termination, even on its last step."""
    model = HexapodModel(HexapodConfig(**KAFKA.kwargs))
    tables = model.tables
    state = int(np.flatnonzero(tables.fallen.any(axis=1) & ~tables.fallen[:, 0])[0])
    init = model.decode_state(state)  # a stance that can fall, and stands if it stays
    venv = CentralVecEnv(1, KAFKA.max_cycles, kafka_options(terminate_on_fall=True, init=init))
    start = venv.reset()
    if at_time_limit:
        for _ in range(KAFKA.max_cycles - 1):
            _, _, dones, _ = step_all(venv, [0])  # stand still: never falls
            assert not dones.any()
    fall = int(np.flatnonzero(tables.fallen[state])[0])
    obs, rewards, dones, infos = step_all(venv, [fall])
    assert dones[0] and infos[0]["TimeLimit.truncated"] is False and infos[0]["fallen"]
    np.testing.assert_array_equal(
        infos[0]["terminal_observation"], model.decode_state(tables.next_state[state, fall])
    )
    assert rewards[0] == pytest.approx(tables.clicks[state, fall] - 12.0)
    np.testing.assert_array_equal(obs, start)


def test_leg_view_infos_are_per_leg_and_end_together():
    venv = LegVecEnv(2, KAFKA.max_cycles, kafka_options())
    obs = venv.reset()
    assert obs.shape == (12, venv.features.size)
    for _ in range(KAFKA.max_cycles):
        zones = venv.episodes.robots.zones
        obs, rewards, dones, infos = step_all(venv, np.ones(12, dtype=np.int64))
    assert dones.all() and len({id(info) for info in infos}) == 12
    np.testing.assert_array_equal(rewards, np.full(12, rewards[0]))
    last = venv.features.of_zones(venv.last_step.next_zones)
    for env, info in enumerate(infos):
        assert info["TimeLimit.truncated"] and info["episode"]["l"] == 10
        assert info["episode"]["r"] == pytest.approx(venv.last_step.returns[env // 6])
        np.testing.assert_array_equal(info["terminal_observation"], last[env])
    np.testing.assert_array_equal(venv.last_step.zones, zones)
    infos[0]["terminal_observation"][:] = -1  # one env's info is its own
    assert infos[1]["terminal_observation"].min() >= 0


@pytest.mark.parametrize("options", [kafka_options(), PRESETS["Cruse"].kwargs])
def test_leg_features_are_the_onehot_observation_and_group(options):
    """Over every joint state: features = the leg's onehot observation, zero padding, its group;
    from zones and from index observations alike."""
    model = HexapodModel(HexapodConfig(**options))
    groups = [model.morphology.roles[name] for name in model.morphology.names]
    features = LegFeatures(model, groups)
    zones = model.decode_state(np.arange(model.n_states))
    table = features.of_zones(zones).reshape(model.n_states, model.n_legs, features.size)
    index = model.observe_index(zones)
    for leg in range(model.n_legs):
        onehot = observe(model, zones, leg, "onehot")
        width = onehot.shape[1]
        np.testing.assert_array_equal(table[:, leg, :width], onehot)
        np.testing.assert_array_equal(table[:, leg, width : features.k_max * model.n_zones], 0)
        group = np.zeros(len(features.group_names))
        group[features.group_names.index(groups[leg])] = 1
        indicator = table[:, leg, features.k_max * model.n_zones :]
        np.testing.assert_array_equal(indicator, np.broadcast_to(group, indicator.shape))
        from_index = features.of_index(index[:, leg], np.full(model.n_states, leg))
        np.testing.assert_array_equal(from_index, table[:, leg])


@pytest.mark.parametrize("view", [CentralVecEnv, LegVecEnv])
def test_vec_check_nan_and_spaces(view):
    venv = VecCheckNan(view(4, 20, NOISY), raise_exception=True, check_inf=True)
    rng = np.random.default_rng(1)
    venv.seed(3)
    obs = venv.reset()
    for _ in range(60):
        assert all(venv.observation_space.contains(o) for o in obs)
        actions = rng.integers(0, venv.action_space.n, size=venv.num_envs)
        obs, rewards, dones, infos = venv.step(actions)
        assert rewards.dtype == np.float32 and dones.dtype == bool and len(infos) == venv.num_envs


def noisy_rollout(seed: int, steps: int = 80) -> tuple[np.ndarray, np.ndarray]:
    venv = CentralVecEnv(3, 15, NOISY)
    assert venv.seed(seed) == [seed, seed + 1, seed + 2]  # SB3's seed(): s + i per sub-env
    actions = np.random.default_rng(0).integers(0, venv.action_space.n, size=(steps, 3))
    return vec_rollout(venv, actions)


def test_same_seed_same_trajectories():
    assert_a_seed_fixes_the_trajectories(noisy_rollout)


def test_a_batch_draws_what_hexapod_batch_env_draws():
    """Without episode ends the leg view steps exactly as HexapodBatchEnv with the same seed."""
    venv = LegVecEnv(3, None, NOISY)
    batch = HexapodBatchEnv(3, None, **NOISY)
    venv.seed(11)
    venv.reset()
    batch.reset(seed=11)
    rng = np.random.default_rng(2)
    for _ in range(50):
        actions = rng.integers(0, 2, size=(3, 6))
        _, rewards, _, _ = venv.step(actions.reshape(-1))
        _, batch_rewards, _, _, _ = batch.step(actions)
        np.testing.assert_array_equal(venv.episodes.robots.zones, batch.zones)
        np.testing.assert_array_equal(rewards.reshape(3, 6)[:, 0], batch_rewards.astype(np.float32))


# -- the baselines -------------------------------------------------------------------------------
TRAINING = {  # learner -> (steps, hyperparameters, seed)
    CentralDQN: (4000, {}, 0),
    SharedDQN: (5000, {}, 1),
}


@pytest.fixture(scope="module")
def random_return() -> float:
    """The mean 10-step return from BCBCBC of uniformly random leg actions (2000 episodes)."""
    batch = HexapodBatchEnv(2000, None, **KAFKA.kwargs)
    batch.reset(seed=0)
    rng = np.random.default_rng(0)
    total = np.zeros(2000)
    for _ in range(KAFKA.max_cycles):
        total += batch.step(rng.integers(0, 2, size=(2000, 6)))[1]
    return float(total.mean())


@functools.cache
def trained_learner(learner_class: type) -> DQNBaseline:
    steps, hyperparameters, seed = TRAINING[learner_class]
    env = kafka_v0.parallel_env()
    return learner_class(env, seed=seed, **hyperparameters).learn(env, steps=steps)


@pytest.fixture(params=[CentralDQN, SharedDQN], ids=lambda c: c.name)
def trained(request) -> DQNBaseline:
    return trained_learner(request.param)


def greedy_return(learner) -> float:
    env = kafka_v0.parallel_env()
    return run_episode(env, lambda obs: learner.act(obs, explore=False), seed=0).team_return


def test_trained_baselines_beat_a_random_policy(trained, random_return):
    assert random_return == pytest.approx(-59, abs=3)
    assert greedy_return(trained) >= random_return + 40
    assert trained.num_timesteps == TRAINING[type(trained)][0]


def test_greedy_controller_agrees_with_greedy_actions(trained):
    controller = trained.greedy_controller()
    env = kafka_v0.parallel_env(init="random")
    for seed in range(40):
        observations, _ = env.reset(seed=seed)
        assert controller.act(observations) == trained.act(observations, explore=False)


def test_central_greedy_controller_is_its_joint_policy():
    trained = trained_learner(CentralDQN)
    model, policy = trained.model, trained.greedy_policy()
    tables = np.array(trained.greedy_controller().leg_tables())  # [L, S] by observation index
    zones = model.decode_state(np.arange(model.n_states))
    legs = tables[np.arange(model.n_legs), model.observe_index(zones)]  # [S, L]
    np.testing.assert_array_equal(legs, model.decode_action(policy))


def test_save_load_round_trip(trained, tmp_path):
    path = tmp_path / "learner.pt"
    trained.save(path)
    loaded = DQNBaseline.load(path, kafka_v0.parallel_env())
    assert type(loaded) is type(trained)
    for key, table in trained.greedy_controller().tables.items():
        np.testing.assert_array_equal(loaded.greedy_controller().tables[key], table)
    inputs = (
        loaded.features.of_zones(np.zeros((1, 6), int))
        if isinstance(loaded, SharedDQN)
        else (np.zeros((1, 6), dtype=np.int64))
    )
    np.testing.assert_array_equal(loaded.q_values(inputs), trained.q_values(inputs))
    observations, _ = kafka_v0.parallel_env().reset(seed=0)
    explored = [trained.act(observations) for _ in range(5)]  # the generator state is restored
    assert [loaded.act(observations) for _ in range(5)] == explored
    assert loaded.num_timesteps == trained.num_timesteps
    data = torch.load(path, weights_only=True)  # plain tensors and a JSON string
    assert set(data) == {"metadata", "policy"}


def test_load_rejects_other_files_and_envs(trained, tmp_path):
    path = tmp_path / "learner.pt"
    trained.save(path)
    other = SharedDQN if isinstance(trained, CentralDQN) else CentralDQN
    with pytest.raises(ValueError, match="holds a"):
        other.load(path, kafka_v0.parallel_env())
    with pytest.raises(ValueError, match="saved for agents"):
        type(trained).load(path, kafka_v0.parallel_env(n_pairs=2, init="random"))
    (tmp_path / "junk.pt").write_bytes(b"not a torch file")
    with pytest.raises(ValueError, match="not a DQN baseline"):
        DQNBaseline.load(tmp_path / "junk.pt", kafka_v0.parallel_env())


@pytest.fixture
def saved_dqn(tmp_path) -> tuple:
    """``(env, path, data)``: a central DQN saved at ``path`` and what ``torch.load`` reads."""
    env = kafka_v0.parallel_env()
    path = tmp_path / "learner.pt"
    CentralDQN(env, seed=0).save(path)
    return env, path, torch.load(path, weights_only=True)


def test_a_dqn_file_that_could_hold_more_than_its_size_is_refused(saved_dqn):
    env, path, data = saved_dqn
    data["policy"]["q_net.q_net.0.weight"] = torch.zeros(2**24)  # 64 MiB
    torch.save(data, path)
    rezipped(path, lambda name, data: (data, zipfile.ZIP_DEFLATED))  # some 100 KiB
    assert path.stat().st_size < 2**20
    message = r"learner\.pt: not a DQN baseline file \(its member .* is compressed"
    with peak_memory() as peak, pytest.raises(ValueError, match=message):
        DQNBaseline.load(path, env)
    assert peak.bytes < 2**22
    torch.save(data, path)  # stored: the tensor is mapped, and refused for its shape
    message = r"learner\.pt: policy: q_net.q_net.0.weight has shape \(16777216,\) of torch.float32"
    with pytest.raises(ValueError, match=message):
        DQNBaseline.load(path, env)


def test_a_dqn_file_declaring_networks_larger_than_it_is_refused_before_building_them(saved_dqn):
    env, path, data = saved_dqn
    meta = json.loads(data["metadata"])
    meta["hyperparameters"]["net_arch"] = [2**16, 2**16]  # 32 GiB of float32 weights
    torch.save({**data, "metadata": json.dumps(meta)}, path)
    message = r"learner\.pt: hyperparameters: net_arch \[65536, 65536\] needs at least"
    with pytest.raises(ValueError, match=message):
        DQNBaseline.load(path, env)


def test_a_truncated_dqn_file_says_why(saved_dqn):
    env, path, _ = saved_dqn
    data = path.read_bytes()
    for cut in (0, 10, len(data) // 2, len(data) - 1):
        path.write_bytes(data[:cut])
        with pytest.raises(
            ValueError, match=r"learner\.pt: not a DQN baseline file \(not a torch "
        ):
            DQNBaseline.load(path, env)


def test_every_leg_explores_on_its_own_draw():
    env = kafka_v0.parallel_env()
    learner = SharedDQN(env, seed=0, n_envs=4)  # 24 sub-envs: 4 robots x 6 legs
    venv = learner.dqn.get_env()
    observations = venv.reset()
    greedy, _ = learner.dqn.predict(observations, deterministic=True)
    learner.dqn.exploration_rate = 0.5
    changed = np.array([learner.dqn.predict(observations)[0] != greedy for _ in range(200)])
    # a leg explores with probability 1/2 and then picks the other of 2 actions half the time
    assert changed.mean() == pytest.approx(0.25, abs=0.03)
    assert np.mean([0 < row.sum() < row.size for row in changed]) > 0.9  # not all or none
    sb3 = SharedDQN(env, seed=0, n_envs=4, independent_exploration=False).dqn
    sb3.exploration_rate = 0.5
    sb3_greedy, _ = sb3.predict(observations, deterministic=True)
    rows = [sb3.predict(observations)[0] != sb3_greedy for _ in range(200)]
    assert np.mean([row.any() for row in rows]) < 0.6  # SB3: the whole batch, or no leg


def test_training_is_determined_by_the_seed():
    env = kafka_v0.parallel_env()

    def run(seed: int) -> np.ndarray:
        learner = SharedDQN(env, seed=seed, n_envs=2, learning_starts=60, gradient_steps=1)
        learner.learn(env, steps=150)
        return learner.q_values(learner.features.of_zones(np.zeros((1, 6), int)))

    np.testing.assert_array_equal(run(3), run(3))
    assert not np.array_equal(run(3), run(4))


class Recorder(Callback):
    def __init__(self, stop_after: int | None = None) -> None:
        self.stop_after = stop_after
        self.steps, self.rewards, self.episodes = 0, [], []

    def on_step(self, transition, infos) -> bool:
        self.steps += 1
        assert set(transition.actions) == set(transition.rewards) == set(infos)
        self.rewards.append(transition.rewards["L1"])
        return self.stop_after is None or self.steps < self.stop_after

    def on_episode_end(self, episode) -> bool:
        self.episodes.append(episode)
        return True


@pytest.mark.parametrize("learner_class", [CentralDQN, SharedDQN])
def test_callbacks_see_every_robot_step_and_episode(learner_class):
    env = kafka_v0.parallel_env()
    learner = learner_class(env, seed=0, n_envs=2, learning_starts=50)
    recorder = Recorder()
    learner.learn(env, episodes=6, callbacks=recorder)  # two robots: 6 episodes after 30 steps
    assert learner.num_episodes == 6 and learner.num_timesteps == recorder.steps == 60
    assert [e.length for e in recorder.episodes] == [10] * 6
    assert sum(e.team_return for e in recorder.episodes) == pytest.approx(sum(recorder.rewards))
    stopper = Recorder(stop_after=7)
    learner.learn(env, steps=100, callbacks=[stopper], progress_bar=True)
    assert stopper.steps == 8  # the batch step in which it asked to stop: 2 robots
    assert learner.num_timesteps == 68


def test_registered():
    assert LEARNERS["central_dqn"] is CentralDQN and LEARNERS["shared_dqn"] is SharedDQN


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"learning_rate": 0.0}, "learning_rate"),
        ({"gamma": 1.0}, "gamma"),
        ({"n_envs": 0}, "n_envs"),
        ({"batch_size": 1.5}, "batch_size"),
        ({"buffer_size": True}, "buffer_size"),
        ({"learning_starts": -1}, "learning_starts"),
        ({"target_update_interval": 0}, "target_update_interval"),
        ({"exploration_final_eps": 1.5}, "exploration_final_eps"),
        ({"exploration_fraction": float("nan")}, "exploration_fraction"),
        ({"tau": 0.0}, "tau"),
        ({"net_arch": (64, 0)}, "net_arch"),
        ({"torch_threads": 0}, "torch_threads"),
        ({"n_steps": 0}, "n_steps"),
        ({"independent_exploration": 1}, "independent_exploration"),
        ({"lr": 1e-3}, "lr"),
        ({"seed": -1}, "seed"),
    ],
)
@pytest.mark.parametrize("learner_class", [CentralDQN, SharedDQN])
def test_bad_hyperparameters_raise(learner_class, kwargs, name):
    with pytest.raises(ValueError, match=name):
        learner_class(kafka_v0.parallel_env(), **kwargs)


def test_bad_arguments_raise():
    env = kafka_v0.parallel_env()
    with pytest.raises(ValueError, match="share"):
        CentralDQN(env, share="roles")
    with pytest.raises(ValueError, match="env"):
        SharedDQN(HexapodCentralEnv())
    learner = SharedDQN(env, n_envs=1)
    with pytest.raises(ValueError, match="exactly one of episodes or steps"):
        learner.learn(env)
    with pytest.raises(ValueError, match="steps"):
        learner.learn(env, steps=0)
    with pytest.raises(ValueError, match="reset_options"):
        learner.learn(env, steps=5, reset_options={"seed": 1})
    with pytest.raises(ValueError, match="env: its agents or spaces"):
        learner.learn(kafka_v0.parallel_env(n_pairs=2, init="random"), steps=5)
    with pytest.raises(ValueError, match="unknown agents"):
        learner.act({"L9": np.zeros(6, dtype=np.int64)})
    with pytest.raises(ValueError, match="greedy_controller"):
        CentralDQN(cruse_v0.parallel_env()).greedy_controller()
    with pytest.raises(ValueError, match="every agent"):
        CentralDQN(env).act({"L1": np.zeros(6, dtype=np.int64)})


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (lambda d, m: m.update(num_timesteps="a"), "num_timesteps: expected an integer"),
        (lambda d, m: m.update(budget=["steps", 1, 9]), "budget elapsed"),
        (lambda d, m: m.update(exploration_rate=2.0), "exploration_rate"),
        (lambda d, m: m.update(hyperparameters={"n_envs": 0}), "n_envs"),
        (lambda d, m: m.update(hyperparameters=3), "hyperparameters: expected a table"),
        (lambda d, m: m.pop("share"), "missing 'share'"),
        (lambda d, m: m.update(rng=None), "rng: expected a saved PCG64 state"),
        (lambda d, m: d["policy"].clear(), r"net_arch \[64, 64\] needs at least 34816 bytes"),
        (
            lambda d, m: d["policy"].update(x=d["policy"].pop("q_net.q_net.0.weight")),
            r"policy: tensors missing \['q_net.q_net.0.weight'\], unknown \['x'\]",
        ),
        (lambda d, m: m.update(version=9), "not a DQN baseline file of format version 1"),
    ],
)
def test_every_malformed_dqn_file_is_a_value_error_naming_it(tmp_path, change, message):
    env = kafka_v0.parallel_env()
    path = tmp_path / "learner.pt"
    SharedDQN(env, seed=0, n_envs=1).save(path)
    data = torch.load(path, weights_only=True)
    meta = json.loads(data["metadata"])
    change(data, meta)
    torch.save({**data, "metadata": json.dumps(meta)}, path)
    with pytest.raises(ValueError, match=rf"learner\.pt: .*{message}"):
        DQNBaseline.load(path, env)


def test_a_dqn_file_that_is_not_one_is_a_value_error_naming_it(tmp_path):
    env = kafka_v0.parallel_env()
    path = tmp_path / "learner.pt"
    SharedDQN(env, seed=0, n_envs=1).save(path)
    whole = path.read_bytes()
    for content in (whole[: len(whole) // 2], b"", b"PK\x03\x04"):
        path.write_bytes(content)
        with pytest.raises(ValueError, match=r"learner\.pt: not a DQN baseline file"):
            DQNBaseline.load(path, env)
    torch.save({"metadata": "{not json"}, path)
    with pytest.raises(ValueError, match=r"learner\.pt: not a DQN baseline file \(metadata"):
        DQNBaseline.load(path, env)


def test_the_dqns_learn_on_the_physics_body_unchanged():
    from hexapod_envs import kafka_physics_v0

    body = kafka_physics_v0.parallel_env()
    learner = SharedDQN(body, seed=0, n_envs=1, learning_starts=20, batch_size=16).learn(
        body, steps=40
    )
    assert type(learner.dqn.get_env().episodes.robots).__name__ == "PhysicsRobotBatch"
    assert learner.num_timesteps == 40 and learner.greedy_controller().tables
