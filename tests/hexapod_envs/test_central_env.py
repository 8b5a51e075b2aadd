"""The centralized Gymnasium env: the official checkers, registration, episodes, bad input."""

from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.error import ResetNeeded
from gymnasium.utils.env_checker import check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

import hexapod_envs  # noqa: F401  (registers the ids)
from hexapod_envs.central import HexapodCentralEnv
from hexapod_envs.presets import PRESETS
from hexapod_envs.registration import register_gymnasium_envs

CENTRAL_IDS = [f"hexapod_envs/{preset}Central-v0" for preset in PRESETS]
NOISY = {"p_fail": 0.2, "slip_std": 0.3, "init": "random"}


@pytest.fixture(autouse=True)
def warnings_are_errors():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        yield


def tripod_actions(env: HexapodCentralEnv, cycle: list[str]) -> list[int]:
    """The cyclic-basis joint actions that walk ``cycle`` (advance where the zone changes)."""
    zones = [env.model.discretization.parse(s, env.model.n_legs) for s in cycle]
    moves = [(b != a).astype(np.int64) for a, b in zip(zones, zones[1:] + zones[:1], strict=True)]
    return [int(env.model.encode_action(m)) for m in moves]


@pytest.mark.parametrize("env_id", CENTRAL_IDS)
def test_gymnasium_checker_passes(env_id):
    check_env(gym.make(env_id).unwrapped)


@pytest.mark.parametrize("env_id", CENTRAL_IDS)
def test_sb3_checker_passes(env_id):
    sb3_check_env(gym.make(env_id))


@pytest.mark.parametrize("render_mode", ["ansi", "rgb_array", "human"])
def test_gymnasium_checker_passes_with_noise_and_render_modes(render_mode, capsys):
    env = gym.make(CENTRAL_IDS[2], render_mode=render_mode, zones=4, **NOISY)
    check_env(env.unwrapped)


def test_module_prefixed_id_makes_the_env():
    env = gym.make("hexapod_envs:hexapod_envs/KafkaCentral-v0")
    assert isinstance(env.unwrapped, HexapodCentralEnv)
    check_env(env.unwrapped)


@pytest.mark.parametrize("preset", list(PRESETS))
def test_registration_follows_the_presets_and_is_idempotent(preset):
    register_gymnasium_envs()  # again: no "overriding" warning, no error
    spec = gym.spec(f"hexapod_envs/{preset}Central-v0")
    assert spec.max_episode_steps == PRESETS[preset].max_cycles
    assert spec.kwargs == PRESETS[preset].kwargs
    env = gym.make(spec.id).unwrapped
    for option, value in PRESETS[preset].kwargs.items():
        assert getattr(env.config, option) == value


def test_spaces_follow_the_configuration():
    env = HexapodCentralEnv(n_pairs=2, zones=4, basis="goto")
    assert env.observation_space == gym.spaces.MultiDiscrete([4, 4, 4, 4])
    assert env.action_space == gym.spaces.Discrete(4**4)


def test_kafka_tripod_walks_the_reference_sixty_clicks_then_truncates():
    env = gym.make("hexapod_envs/KafkaCentral-v0")
    cycle = ["BCBCBC", "CACACA", "CBCBCB", "ACACAC"]
    actions = tripod_actions(env.unwrapped, cycle)
    obs, info = env.reset(seed=0)
    names = env.unwrapped.model.discretization
    total, seen = 0.0, [names.format(obs)]
    for t in range(10):
        obs, reward, terminated, truncated, info = env.step(actions[t % 4])
        total += reward
        seen.append(names.format(obs))
        assert not terminated and truncated == (t == 9) and not info["fallen"]
    assert total == pytest.approx(60.0, abs=1e-4)
    assert info["odometer"] == pytest.approx(60.0, abs=1e-4)
    assert seen == (cycle * 3)[:11]


def falling_step(env: HexapodCentralEnv) -> tuple[str, int]:
    """A start and a joint action from it that falls."""
    tables = env.model.tables
    state, action = np.argwhere(tables.fallen)[0]
    return env.model.discretization.format(env.model.decode_state(state)), int(action)


@pytest.mark.parametrize("terminate_on_fall", [False, True])
def test_a_fall_is_penalised_and_terminates_only_if_asked(terminate_on_fall):
    env = HexapodCentralEnv(terminate_on_fall=terminate_on_fall, fall_penalty=0.5)
    start, action = falling_step(env)
    env.reset(seed=0, options={"init": start})
    _, reward, terminated, truncated, info = env.step(action)
    assert info["fallen"] and info["displacement"] == 0.0 and info["odometer"] == 0.0
    assert reward == -0.5 * 12
    assert terminated == terminate_on_fall and not truncated
    if terminate_on_fall:
        with pytest.raises(ResetNeeded):
            env.step(0)
        env.reset()
    env.step(0)


def test_rewards_and_infos_add_up_over_a_noisy_run():
    env = HexapodCentralEnv(odometer="integer", **NOISY)
    env.reset(seed=3)
    odometer = rewards = 0.0
    rng = np.random.default_rng(0)
    for _ in range(300):
        _, reward, _, _, info = env.step(int(rng.integers(env.action_space.n)))
        odometer += info["displacement"]
        rewards += reward + 12 * info["fallen"]
        assert info["odometer"] == pytest.approx(odometer)
        assert reward == int(reward)
    assert rewards == np.floor(odometer)


def test_same_seed_same_trajectory_over_many_steps():
    def run(seed: int) -> list:
        env = HexapodCentralEnv(**NOISY)
        trajectory = [env.reset(seed=seed)]
        rng = np.random.default_rng(1)
        for _ in range(400):
            trajectory.append(env.step(int(rng.integers(env.action_space.n))))
        return trajectory

    first, again, other = run(7), run(7), run(8)
    assert repr(first) == repr(again)
    assert repr(first) != repr(other)


def test_reset_options_set_the_start_for_one_episode():
    env = HexapodCentralEnv(init="BCBCBC")
    obs, _ = env.reset(seed=0, options={"init": "AAAAAA"})
    assert obs.tolist() == [0] * 6
    assert env.reset()[0].tolist() == [1, 2, 1, 2, 1, 2]
    assert (
        env.reset(options={"init": np.array([2, 2, 2, 1, 1, 1])})[0].tolist() == [2] * 3 + [1] * 3
    )


def test_returned_observations_and_infos_are_fresh():
    env = HexapodCentralEnv(init="BCBCBC")
    obs, info = env.reset(seed=0)
    obs[:] = 0
    info["odometer"] = 99
    again, _, _, _, info2 = env.step(0)
    assert again.tolist() == [1, 2, 1, 2, 1, 2] and info2["odometer"] == 0.0


@pytest.mark.parametrize(
    "options, match",
    [
        ({"p_fail": 1.5}, "p_fail"),
        ({"zones": 5}, "zones"),
        ({"max_cycles": 10}, "unknown option"),
        ({"render_mode": "svg"}, "render_mode"),
        ({"init": "BCB"}, "init"),
        ({"faults": {"L9": "stuck"}}, "faults"),
    ],
)
def test_bad_options_raise_value_errors(options, match):
    with pytest.raises(ValueError, match=match):
        HexapodCentralEnv(**options)


@pytest.mark.parametrize("action", [-1, 64, 1.0, "1", None, np.array([1, 2])])
def test_bad_actions_raise(action):
    env = HexapodCentralEnv()
    env.reset(seed=0)
    with pytest.raises(ValueError, match="action"):
        env.step(action)


def test_numpy_integer_actions_are_accepted():
    env = HexapodCentralEnv()
    env.reset(seed=0)
    env.step(np.int64(3))
    env.step(np.array(5))


@pytest.mark.parametrize(
    "options", [{"init": "XYZXYZ"}, {"init": [0, 1]}, "BCBCBC", {"init": "BCBCBC!"}]
)
def test_bad_reset_options_raise(options):
    env = HexapodCentralEnv()
    with pytest.raises(ValueError, match=r"init|options"):
        env.reset(seed=0, options=options)


def test_step_and_render_before_reset_raise():
    env = HexapodCentralEnv(render_mode="ansi")
    with pytest.raises(ResetNeeded):
        env.step(0)
    with pytest.raises(ResetNeeded):
        env.render()


def test_ansi_render_is_the_gait_diagram_of_the_episode():
    env = HexapodCentralEnv(render_mode="ansi", init="BCBCBC")
    env.reset(seed=0)
    for action in tripod_actions(env, ["BCBCBC", "CACACA", "CBCBCB", "ACACAC"]):
        env.step(action)
    text = env.render()
    rows = dict(line.split() for line in text.splitlines()[:6])
    assert rows == {
        "L1": "BCCAB",
        "L2": "CABCC",
        "L3": "BCCAB",
        "R1": "CABCC",
        "R2": "BCCAB",
        "R3": "CABCC",
    }
    assert text.splitlines()[-1] == "odometer 24.0 clicks"


def test_rgb_and_human_render(capsys):
    env = HexapodCentralEnv(render_mode="rgb_array")
    env.reset(seed=0)
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3
    human = HexapodCentralEnv(render_mode="human", init="BCBCBC")
    human.reset(seed=0)
    assert human.step(63) is not None and human.render() is None
    assert "L1" in capsys.readouterr().out


def test_render_without_mode_warns():
    env = HexapodCentralEnv()
    env.reset(seed=0)
    with pytest.warns(UserWarning, match="render_mode"):
        assert env.render() is None


def test_a_presets_start_follows_n_pairs():
    env = gym.make("hexapod_envs/KafkaCentral-v0", n_pairs=2)
    assert env.unwrapped.config.init == "BCCB"
    assert env.reset(seed=0)[0].tolist() == [1, 2, 2, 1]
    vec = gym.make_vec("hexapod_envs/KafkaCentral-v0", num_envs=2, n_pairs=4)
    assert vec.config.init == "BCBCCBCB"
