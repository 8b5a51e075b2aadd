"""The continuous face's per-leg SB3 VecEnv (agents/sb3_continuous.py): the continuous env's legs
stepped through the one physics, SB3's autoreset and infos, seeding, bad actions, and PPO on it."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.vec_env import VecCheckNan
from vec_rollouts import assert_a_seed_fixes_the_trajectories, vec_rollout

from agents.sb3_continuous import ContinuousLegVecEnv
from hexapod_envs import cruse_physics_continuous_v0, kafka_physics_continuous_v0
from hexapod_envs.presets import DISCRETE_ONLY, PRESETS

KAFKA = PRESETS["Kafka"]
OPTIONS = KAFKA.options(DISCRETE_ONLY)
NOISY = {**OPTIONS, "init": "random", "reset_noise_scale": 0.05}


def random_actions(seed: int, steps: int, n: int) -> np.ndarray:
    return np.random.default_rng(seed).uniform(-1.0, 1.0, size=(steps, n, 2)).astype(np.float32)


@pytest.mark.parametrize("preset", ["Kafka", "Cruse"])
def test_each_sub_env_is_a_leg_of_the_continuous_env(preset):
    """One robot: sub-env j sees leg j's observation of the PettingZoo continuous env (seeded
    alike, the same actions), zero padding and its role one-hot, and gets the robot's reward."""
    spec = PRESETS[preset]
    module = {"Kafka": kafka_physics_continuous_v0, "Cruse": cruse_physics_continuous_v0}[preset]
    env = module.parallel_env(init="random", reset_noise_scale=0.05, max_cycles=100)
    options = {**spec.options(DISCRETE_ONLY), "init": "random", "reset_noise_scale": 0.05}
    venv = ContinuousLegVecEnv(1, None, options)
    venv.seed(7)
    obs = venv.reset()
    pz_obs, _ = env.reset(seed=7)
    width = venv.body.width
    roles = sorted(set(env.roles.values()), key=list(env.roles.values()).index)
    for step, actions in enumerate(random_actions(0, 12, 6)):
        for j, agent in enumerate(env.possible_agents):
            size = pz_obs[agent].size
            np.testing.assert_array_equal(obs[j, :size], pz_obs[agent])
            np.testing.assert_array_equal(obs[j, size:width], 0)
            np.testing.assert_array_equal(
                obs[j, width:], np.eye(len(roles))[roles.index(env.roles[agent])]
            )
        obs, rewards, dones, infos = venv.step(actions)
        pz_obs, pz_rewards, _, _, pz_infos = env.step(
            dict(zip(env.possible_agents, actions, strict=True))
        )
        assert not dones.any() and rewards.dtype == np.float32, step
        np.testing.assert_array_equal(rewards, np.float32(pz_rewards[env.possible_agents[0]]))
        info = pz_infos[env.possible_agents[0]]
        assert infos[5]["odometer"] == info["odometer"] and infos[5]["fallen"] == info["fallen"]


def test_spaces_autoreset_and_infos_per_leg():
    """At the time limit every leg of a robot is done together, its info holds the episode's
    last observation (what a twin without a time limit sees) and the next episode starts."""
    venv = VecCheckNan(ContinuousLegVecEnv(2, KAFKA.max_cycles, NOISY), raise_exception=True)
    twin = ContinuousLegVecEnv(2, None, NOISY)
    assert venv.num_envs == 12 and venv.action_space.shape == (2,)
    venv.seed(3)
    twin.seed(3)
    obs, _ = venv.reset(), twin.reset()
    for step, actions in enumerate(random_actions(1, KAFKA.max_cycles, 12)):
        assert all(venv.observation_space.contains(o) for o in obs)
        obs, rewards, dones, infos = venv.step(actions)
        twin_obs, twin_rewards, _, _ = twin.step(actions)
        assert len({id(info) for info in infos}) == 12
        np.testing.assert_array_equal(rewards, twin_rewards)
        if step < KAFKA.max_cycles - 1:
            assert not dones.any() and "terminal_observation" not in infos[0]
            np.testing.assert_array_equal(obs, twin_obs)
    assert dones.all()
    np.testing.assert_array_equal(rewards.reshape(2, 6), np.repeat(rewards[::6, None], 6, 1))
    step = venv.venv.last_step
    assert step.actions.shape == (2, 6, 2)
    for env, info in enumerate(infos):
        assert info["TimeLimit.truncated"] is True and info["episode"]["l"] == KAFKA.max_cycles
        assert info["episode"]["r"] == pytest.approx(step.returns[env // 6])
        np.testing.assert_array_equal(info["terminal_observation"], twin_obs[env])
    assert (venv.venv.episodes.robots.steps == 0).all()  # the next episode's first observation
    assert not np.array_equal(obs, twin_obs)
    np.testing.assert_array_equal(obs[:, -3:], np.tile(np.eye(3), (4, 1)))


def rollout(seed: int, steps: int = 15) -> tuple[np.ndarray, np.ndarray]:
    venv = ContinuousLegVecEnv(2, 6, NOISY)
    assert venv.seed(seed) == [seed + i for i in range(12)]
    return vec_rollout(venv, random_actions(2, steps, 12))


def test_same_seed_same_trajectories():
    assert_a_seed_fixes_the_trajectories(rollout)


def test_a_fall_with_terminate_on_fall_is_a_termination():
    venv = ContinuousLegVecEnv(1, None, {**OPTIONS, "terminate_on_fall": True})
    venv.reset()
    lifted = np.tile([0.0, 1.0], (6, 1))  # every foot up: the torso drops
    for _ in range(10):
        _, rewards, dones, infos = venv.step(lifted)
        if dones.any():
            break
    assert dones.all() and infos[0]["fallen"] and infos[0]["TimeLimit.truncated"] is False
    assert rewards[0] < 0 and "terminal_observation" in infos[0]


@pytest.mark.parametrize(
    "actions", [np.zeros((6, 3)), np.zeros(6), np.full((6, 2), np.nan), [["a", "b"]] * 6]
)
def test_bad_actions_are_errors_naming_them(actions):
    venv = ContinuousLegVecEnv(1, None, OPTIONS)
    venv.reset()
    with pytest.raises(ValueError, match=r"actions: expected \[6, 2\] finite numbers"):
        venv.step(actions)


def test_the_discrete_faces_options_are_refused():
    with pytest.raises(ValueError, match="basis"):
        ContinuousLegVecEnv(1, None, {**OPTIONS, "basis": "cyclic"})


def test_ppo_shared_per_leg_learns_on_it():
    torch.set_num_threads(1)
    venv = ContinuousLegVecEnv(1, KAFKA.max_cycles, OPTIONS)
    model = PPO("MlpPolicy", venv, seed=0, n_steps=16, batch_size=48, n_epochs=2, device="cpu")
    probe = venv.reset()
    before, _ = model.predict(probe, deterministic=True)
    model.learn(total_timesteps=2 * 16 * 6)
    after, _ = model.predict(probe, deterministic=True)
    assert model.num_timesteps == 2 * 16 * 6 and after.shape == (6, 2)
    assert not np.allclose(before, after)  # the shared policy was trained
