"""Robots of any backend walking joint policies: the one way a policy is walked and scored."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from hexapod_envs import validation as check
from hexapod_envs.backend import Robots


@dataclass(frozen=True)
class Walk:
    """Record what ``n`` robots did in ``T`` decision steps, step by step.

    Attributes:
        reward: ``[T, n]`` the reward of each step (fall penalties included).
        clicks: ``[T, n]`` the clicks walked in each step (distance only).
        fallen: ``[T, n]`` whether the step fell.
        states: ``[T + 1, n]`` the joint states, from the start.
    """

    reward: np.ndarray
    clicks: np.ndarray
    fallen: np.ndarray
    states: np.ndarray

    @property
    def speed(self) -> np.ndarray:
        """Return ``[n]`` the clicks walked per step (distance only), summed in step order as the
        odometer sums them."""
        return np.cumsum(self.clicks, axis=0)[-1] / len(self.clicks)

    @property
    def mean_reward(self) -> np.ndarray:
        """Return ``[n]`` the reward per step, summed in step order."""
        return np.cumsum(self.reward, axis=0)[-1] / len(self.reward)

    @property
    def falls(self) -> np.ndarray:
        """Return ``[n]`` the number of steps that fell."""
        return self.fallen.sum(axis=0)


def walk(
    robots: Robots,
    policy: np.ndarray,
    steps: int,
    rng: np.random.Generator,
    *,
    policy_of: np.ndarray | None = None,
    on_frame: Callable[[], None] | None = None,
    frames: int = 1,
) -> Walk:
    """Step ``robots`` (of any backend) from where they stand for ``steps`` joint policy steps.

    Args:
        robots: the robots, reset by the caller (:meth:`Robots.reset`).
        policy: ``[n_states]`` joint actions walked by every robot, or ``[P, n_states]``
            policies, robot ``i`` walking ``policy[policy_of[i]]``.
        steps: decision steps, at least 1.
        rng: the generator of every draw the robots make.
        policy_of: ``[robots.n]`` the policy row of each robot, for ``[P, n_states]`` policies
            (default: robot ``i`` walks row ``i``, so ``P`` must be ``robots.n``).
        on_frame: called ``frames`` times in every step by robots that render
            (:meth:`~hexapod_envs.physics.robots.PhysicsRobotBatch.step_joint`); rendering
            changes nothing in the walk.
        frames: calls of ``on_frame`` per step.

    Returns:
        The :class:`Walk` record of every robot.

    Raises:
        ValueError: a policy that is not valid joint actions of the robots' model, a bad
            ``policy_of`` or ``steps``.
    """
    model = robots.model
    check.integer("steps", steps, 1)
    if np.ndim(policy) == 1:
        policy = check.index_array("policy", policy, (model.n_states,), model.n_joint_actions)
        rows, policy = np.zeros(robots.n, dtype=np.int64), policy[None]
    else:
        shape = (np.shape(policy)[0] if policy_of is not None else robots.n, model.n_states)
        policy = check.index_array("policy", policy, shape, model.n_joint_actions)
        if policy_of is None:
            rows = np.arange(robots.n)
        else:
            rows = check.index_array("policy_of", policy_of, (robots.n,), len(policy))
    options = {} if on_frame is None else {"on_frame": on_frame, "frames": frames}
    states = [robots.state.copy()]
    reward, clicks, fallen = [], [], []
    for _ in range(steps):
        outcome = robots.step_joint(policy[rows, robots.state], rng, **options)
        reward.append(outcome.reward)
        clicks.append(outcome.clicks)
        fallen.append(outcome.fallen)
        states.append(robots.state.copy())
    return Walk(np.array(reward), np.array(clicks), np.array(fallen), np.array(states))
