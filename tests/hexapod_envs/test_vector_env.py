"""The batched envs: next-step autoreset against Gymnasium's own SyncVectorEnv, seeding, shapes,
the per-leg batch against the central batch, bad input."""

from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.error import ResetNeeded
from gymnasium.vector import AutoresetMode, SyncVectorEnv

import hexapod_envs  # noqa: F401  (registers the ids)
from hexapod_envs.central import HexapodCentralEnv
from hexapod_envs.vector import HexapodBatchEnv, HexapodVectorEnv

NOISY = {"p_fail": 0.2, "slip_std": 0.3, "init": "random"}
FALLING = {"terminate_on_fall": True, "fall_penalty": 0.5}
# Actions that fall often and walk sometimes, so that episodes end at different times.
CONFIGS = [
    {"init": "BCBCBC", **FALLING},
    {"zones": 4, "coupling": "sparse", "init": "DCCABD", **FALLING},
    {"basis": "goto", "n_pairs": 2, "init": "BCCB", "odometer": "integer", **FALLING},
]


@pytest.fixture(autouse=True)
def warnings_are_errors():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        yield


def random_joint_actions(env, rng: np.random.Generator) -> np.ndarray:
    return rng.integers(0, env.single_action_space.n, size=env.num_envs)


def sync_reference(num_envs: int, max_episode_steps: int, **options) -> SyncVectorEnv:
    """Gymnasium's reference vectorisation of the central env (next-step autoreset)."""
    return SyncVectorEnv(
        [
            lambda: gym.wrappers.TimeLimit(HexapodCentralEnv(**options), max_episode_steps)
            for _ in range(num_envs)
        ],
        autoreset_mode=AutoresetMode.NEXT_STEP,
    )


def assert_same_step(ours, reference):
    assert len(ours) == len(reference)
    for mine, theirs in zip(ours[:-1], reference[:-1], strict=True):
        np.testing.assert_array_equal(mine, theirs)
    assert ours[-1].keys() == reference[-1].keys()
    for key, value in reference[-1].items():
        np.testing.assert_array_equal(ours[-1][key], value, err_msg=key)
        assert ours[-1][key].dtype == value.dtype, key


@pytest.mark.parametrize("options", CONFIGS)
def test_vector_env_steps_exactly_as_gymnasium_sync_vector_env(options):
    """Deterministic dynamics: every step, autoreset and info equals Gymnasium's reference."""
    ours = HexapodVectorEnv(num_envs=5, max_episode_steps=7, **options)
    reference = sync_reference(5, 7, **options)
    assert_same_step(ours.reset(seed=0), reference.reset(seed=0))
    rng = np.random.default_rng(0)
    ends = 0
    for _ in range(200):
        actions = random_joint_actions(ours, rng)
        step = ours.step(actions)
        assert_same_step(step, reference.step(actions))
        ends += int((step[2] | step[3]).sum())
    assert ends > 50  # many autoresets, from falls and from the time limit


def test_one_noisy_robot_steps_exactly_as_gymnasium_sync_vector_env():
    """Seeded noise: a batch of one draws the same stream as the central env it vectorises."""
    options = {**NOISY, "zones": 4, **FALLING}
    ours = HexapodVectorEnv(num_envs=1, max_episode_steps=9, **options)
    reference = sync_reference(1, 9, **options)
    assert_same_step(ours.reset(seed=11), reference.reset(seed=11))
    rng = np.random.default_rng(1)
    for _ in range(500):
        actions = random_joint_actions(ours, rng)
        assert_same_step(ours.step(actions), reference.step(actions))


@pytest.mark.parametrize("env_class", [HexapodVectorEnv, HexapodBatchEnv])
def test_next_step_autoreset_ignores_the_action_and_returns_the_new_start(env_class):
    env = env_class(num_envs=2, max_episode_steps=2, init="BCBCBC")
    start, _ = env.reset(seed=0)
    stay = np.zeros(env.num_envs if env_class is HexapodVectorEnv else (2, 6), dtype=np.int64)
    advance = stay + (63 if env_class is HexapodVectorEnv else 1)
    for t in range(2):
        obs, reward, terminated, truncated, info = env.step(advance)
        assert not terminated.any() and truncated.tolist() == [t == 1] * 2
    assert (info["odometer"] != 0).all() and not (obs == start).all()
    for actions in (stay, advance):
        probe = env_class(num_envs=2, max_episode_steps=2, init="BCBCBC")
        probe.reset(seed=0)
        for _ in range(2):
            probe.step(advance)
        obs, reward, terminated, truncated, info = probe.step(actions)
        np.testing.assert_array_equal(obs, start)
        assert (reward == 0).all() and not terminated.any() and not truncated.any()
        assert (info["odometer"] == 0).all() and not info["fallen"].any()
        assert (info["displacement"] == 0).all()
    obs, reward, terminated, truncated, info = probe.step(advance)  # the new episode's first step
    assert not truncated.any() and (reward != 0).any()


def test_only_the_ended_robots_are_autoreset():
    env = HexapodVectorEnv(num_envs=3, init="BCBCBC", **FALLING)
    start, action = next(
        (s, a) for s, a in np.argwhere(env.model.tables.fallen) if not env.model.tables.fallen[s, 0]
    )
    env.reset(seed=0, options={"init": env.model.decode_state(start)})
    _, _, terminated, _, _ = env.step(np.array([action, 0, 0]))
    assert terminated.tolist() == [True, False, False]
    obs, reward, terminated, _, _ = env.step(np.array([0, 0, 0]))
    assert obs[0].tolist() == [1, 2, 1, 2, 1, 2]
    np.testing.assert_array_equal(obs[1:], np.repeat(env.model.decode_state([start]), 2, axis=0))
    assert reward[0] == 0.0 and not terminated.any()


@pytest.mark.parametrize("env_class", [HexapodVectorEnv, HexapodBatchEnv])
def test_seeding_is_deterministic_over_many_steps(env_class):
    def run(seed: int) -> list:
        env = env_class(num_envs=16, max_episode_steps=25, **NOISY, **FALLING)
        trajectory = [env.reset(seed=seed)]
        rng = np.random.default_rng(2)
        for _ in range(300):
            if env_class is HexapodVectorEnv:
                actions = rng.integers(0, env.single_action_space.n, size=16)
            else:
                actions = rng.integers(0, env.n_actions, size=(16, env.n_legs))
            trajectory.append(env.step(actions))
        return trajectory

    first, again, other = run(5), run(5), run(6)
    assert repr(first) == repr(again)
    assert repr(first) != repr(other)


def test_vector_env_spaces_shapes_and_dtypes():
    env = HexapodVectorEnv(num_envs=4, max_episode_steps=5, zones=4, **NOISY)
    assert env.metadata["autoreset_mode"] is AutoresetMode.NEXT_STEP
    assert env.single_observation_space == gym.spaces.MultiDiscrete([4] * 6)
    assert env.single_action_space == gym.spaces.Discrete(64)
    assert env.observation_space.shape == (4, 6) and env.action_space.shape == (4,)
    obs, info = env.reset(seed=0)
    assert env.observation_space.contains(obs) and obs.dtype == np.int64
    env.action_space.seed(0)
    for _ in range(20):
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        assert env.observation_space.contains(obs)
        assert reward.shape == (4,) and reward.dtype == np.float64
        assert terminated.shape == truncated.shape == (4,)
        assert terminated.dtype == truncated.dtype == np.bool_
        for key in ("odometer", "displacement", "fallen"):
            assert info[key].shape == (4,) and info[f"_{key}"].all()


def test_make_vec_builds_the_batched_env_of_a_preset():
    env = gym.make_vec("hexapod_envs/KafkaCentral-v0", num_envs=3)
    assert isinstance(env, HexapodVectorEnv)
    assert env.max_episode_steps == 10 and env.config.init == "BCBCBC"
    obs, _ = env.reset(seed=0)
    assert obs.tolist() == [[1, 2, 1, 2, 1, 2]] * 3


@pytest.mark.parametrize("options", [{}, {"zones": 4, "coupling": "sparse", "basis": "goto"}])
def test_batch_env_spaces_shapes_and_dtypes(options):
    env = HexapodBatchEnv(num_envs=5, max_episode_steps=4, **options, **NOISY)
    model = env.model
    assert env.metadata["autoreset_mode"] is AutoresetMode.NEXT_STEP
    sizes = model.n_zones**model.obs_sizes
    assert env.single_observation_space == gym.spaces.MultiDiscrete(sizes)
    assert env.single_action_space == gym.spaces.MultiDiscrete([model.n_actions] * 6)
    assert env.observation_space.shape == env.action_space.shape == (5, 6)
    np.testing.assert_array_equal(env.obs_sizes, sizes)
    obs, infos = env.reset(seed=0)
    assert env.observation_space.contains(obs)
    assert sorted(infos) == ["displacement", "fallen", "odometer"]
    assert not infos["odometer"].any() and not infos["fallen"].any()
    env.action_space.seed(0)
    for _ in range(12):
        obs, reward, *_, infos = env.step(env.action_space.sample())
        assert env.observation_space.contains(obs) and reward.shape == (5,)
        assert all(value.shape == (5,) for value in infos.values())


@pytest.mark.parametrize("env_class", [HexapodVectorEnv, HexapodBatchEnv])
def test_vector_envs_from_a_preset(env_class):
    env = env_class.from_preset("Kafka", num_envs=3)
    assert env.max_episode_steps == 10 and env.config.init == "BCBCBC" and env.num_envs == 3
    assert env.config.coupling == "full" and env.model.n_zones == 3
    obs, _ = env.reset(seed=0)
    zones = obs if env_class is HexapodVectorEnv else env.zones
    assert zones.tolist() == [[1, 2, 1, 2, 1, 2]] * 3
    two = env_class.from_preset("Kafka", num_envs=2, n_pairs=2, max_episode_steps=3, p_fail=0.1)
    assert two.config.init == "BCCB" and two.max_episode_steps == 3 and two.config.p_fail == 0.1
    assert env_class.from_preset("Cruse").config.coupling == "sparse"
    with pytest.raises(ValueError, match="preset: expected one of"):
        env_class.from_preset("kafka")


def test_batch_env_observations_are_each_legs_index():
    env = HexapodBatchEnv(num_envs=64, max_episode_steps=8, zones=4, coupling="sparse", **NOISY)
    assert env.agents == ("L1", "L2", "L3", "R1", "R2", "R3")
    assert env.obs_sizes.tolist() == [64, 256, 64, 64, 256, 64]  # the paper's 384 entries
    assert env.n_actions == 2 and env.roles["L2"] == "centre"
    assert env.mirror_pairs == (("L1", "R1"), ("L2", "R2"), ("L3", "R3"))
    assert env.autoreset_mode is AutoresetMode.NEXT_STEP
    obs, _ = env.reset(seed=0)
    rng = np.random.default_rng(3)
    for _ in range(50):
        zones = env.zones
        assert zones.shape == (64, 6) and zones.min() >= 0 and zones.max() < 4
        np.testing.assert_array_equal(obs, env.model.observe_index(zones))
        np.testing.assert_array_equal(env.state(), env.model.encode_state(zones))
        assert obs.shape == (64, 6) and (obs >= 0).all() and (obs < env.obs_sizes).all()
        obs, reward, terminated, truncated, info = env.step(rng.integers(0, 2, size=(64, 6)))
        assert reward.shape == terminated.shape == truncated.shape == (64,)
        assert sorted(info) == ["displacement", "fallen", "odometer"]


@pytest.mark.parametrize("options", [NOISY, {**NOISY, "basis": "goto", "zones": 4}])
def test_batch_env_is_the_vector_env_with_leg_actions(options):
    """The same seed and the same actions, per leg or joint: the same trajectories."""
    joint = HexapodVectorEnv(num_envs=12, max_episode_steps=6, **options, **FALLING)
    legs = HexapodBatchEnv(num_envs=12, max_episode_steps=6, **options, **FALLING)
    zones, _ = joint.reset(seed=4)
    obs, _ = legs.reset(seed=4)
    rng = np.random.default_rng(4)
    for _ in range(200):
        np.testing.assert_array_equal(legs.zones, zones)
        np.testing.assert_array_equal(obs, legs.model.observe_index(zones))
        actions = random_joint_actions(joint, rng)
        zones, *rest, info = joint.step(actions)
        obs, *leg_rest, leg_info = legs.step(joint.model.decode_action(actions))
        for mine, theirs in zip(leg_rest, rest, strict=True):
            np.testing.assert_array_equal(mine, theirs)
        for key, value in leg_info.items():
            np.testing.assert_array_equal(value, info[key])


@pytest.mark.parametrize("dtype", [np.uint8, np.int16, np.uint32, np.uint64])
@pytest.mark.parametrize("options", [{}, {"zones": 4, "basis": "goto"}])
def test_actions_of_any_integer_dtype_step_as_int64(dtype, options):
    """Small dtypes (cheaper to read), uint64 and int64 give the same trajectories, per leg and
    joint, compiled or not."""
    rng = np.random.default_rng(1)
    for env_class, shape in ((HexapodBatchEnv, (8, 6)), (HexapodVectorEnv, (8,))):
        envs = [env_class(num_envs=8, p_fail=0.2, **options, **FALLING) for _ in range(2)]
        for env in envs:
            env.reset(seed=1)
        model = envs[0].model
        high = model.n_actions if env_class is HexapodBatchEnv else model.n_joint_actions
        high = min(high, np.iinfo(dtype).max + 1)
        for _ in range(50):
            actions = rng.integers(0, high, size=shape)
            wide, narrow = envs[0].step(actions), envs[1].step(actions.astype(dtype))
            for mine, theirs in zip(wide[:4], narrow[:4], strict=True):
                np.testing.assert_array_equal(mine, theirs)


def test_batch_env_returns_fresh_arrays():
    env = HexapodBatchEnv(num_envs=2, init="BCBCBC")
    obs, _ = env.reset(seed=0)
    kept = obs.copy()
    obs[:] = 0
    env.zones[:] = 0
    env.state()[:] = 0
    np.testing.assert_array_equal(env.step(np.zeros((2, 6), dtype=int))[0], kept)


@pytest.mark.parametrize("env_class", [HexapodVectorEnv, HexapodBatchEnv])
@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"num_envs": 0}, "num_envs"),
        ({"num_envs": -2}, "num_envs"),
        ({"num_envs": 2.0}, "num_envs"),
        ({"num_envs": True}, "num_envs"),
        ({"max_episode_steps": 0}, "max_episode_steps"),
        ({"max_episode_steps": 1.5}, "max_episode_steps"),
        ({"p_fail": -0.1}, "p_fail"),
        ({"render_mode": "ansi"}, r"^render_mode: the vector envs render nothing .* got 'ansi'"),
    ],
)
def test_bad_options_raise_value_errors(env_class, kwargs, match):
    with pytest.raises(ValueError, match=match):
        env_class(**kwargs)


@pytest.mark.parametrize(
    "actions",
    [
        np.zeros(4, dtype=np.int64),  # one short
        np.zeros((3, 1), dtype=np.int64),
        np.zeros(3),  # floats
        np.array([0, 1, 64]),
        np.array([-1, 0, 0]),
        np.array([True, False, True]),
        [0, 1, "2"],
        [0, True, 1],  # numpy would read True as 1
    ],
)
def test_vector_env_bad_actions_raise(actions):
    env = HexapodVectorEnv(num_envs=3)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="actions"):
        env.step(actions)


@pytest.mark.parametrize(
    "actions",
    [
        np.zeros(3, dtype=np.int64),
        np.zeros((3, 5), dtype=np.int64),
        np.zeros((3, 6)),
        np.full((3, 6), 2),
        np.full((3, 6), -1),
    ],
)
def test_batch_env_bad_actions_raise(actions):
    env = HexapodBatchEnv(num_envs=3)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="actions"):
        env.step(actions)


def test_list_actions_are_accepted():
    env = HexapodVectorEnv(num_envs=2)
    env.reset(seed=0)
    env.step([0, 63])


@pytest.mark.parametrize("env_class", [HexapodVectorEnv, HexapodBatchEnv])
def test_step_before_reset_and_bad_reset_options_raise(env_class):
    env = env_class(num_envs=2)
    actions = np.zeros((2,) if env_class is HexapodVectorEnv else (2, 6), dtype=np.int64)
    with pytest.raises(ResetNeeded):
        env.step(actions)
    with pytest.warns(UserWarning, match=r"\['reset_mask'\] ignored"):
        env.reset(seed=0, options={"reset_mask": np.ones(2, dtype=bool)})
    with pytest.raises(ValueError, match="options"):
        env.reset(seed=0, options=["init"])
    with pytest.raises(ValueError, match="init"):
        env.reset(seed=0, options={"init": "BCB"})


@pytest.mark.parametrize(
    "env_id", ["hexapod_envs/KafkaCentral-v0", "hexapod_envs/KafkaPhysicsCentral-v0"]
)
def test_make_vec_says_what_a_vector_env_renders(env_id):
    assert gym.make_vec(env_id, num_envs=2, render_mode=None).render_mode is None
    with pytest.raises(
        ValueError,
        match=r"^render_mode: the vector envs render nothing \(their "
        r"render_modes are \[\]\); expected None, got 'rgb_array': render one ",
    ):
        gym.make_vec(env_id, num_envs=2, render_mode="rgb_array")
