"""What the tests of the Stable-Baselines3 ``VecEnv`` views share: a rollout of given actions,
and the check that a seed fixes it."""

from __future__ import annotations

from collections.abc import Callable, Iterable

import numpy as np


def vec_rollout(venv, actions: Iterable[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """Return the observations (the reset's first) and rewards of ``venv`` stepped through
    ``actions`` from a reset."""
    observations, rewards = [venv.reset()], []
    for step_actions in actions:
        obs, reward, _, _ = venv.step(step_actions)
        observations.append(obs)
        rewards.append(reward)
    return np.array(observations), np.array(rewards)


def assert_a_seed_fixes_the_trajectories(rollout: Callable[[int], tuple]) -> None:
    """Assert that ``rollout(seed)`` is the same for one seed twice and differs for another."""
    first, again, other = rollout(5), rollout(5), rollout(6)
    for a, b in zip(first, again, strict=True):
        np.testing.assert_array_equal(a, b)
    assert not np.array_equal(first[0], other[0])
