"""Robots walking a joint policy in physics: the measure of a controller on the body."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from hexapod_envs import validation as check
from hexapod_envs.analysis import solve_average_reward, tripod_cycle
from hexapod_envs.model import HexapodModel
from hexapod_envs.physics.params import PhysicsParams
from hexapod_envs.physics.robots import PhysicsRobotBatch


@dataclass(frozen=True)
class Walk:
    """What ``n`` robots did in ``T`` decision steps, step by step (on the body; or on the
    kinematic model, for comparison, the same record).

    Attributes:
        reward: ``[T, n]`` the reward of each step (fall penalties included).
        clicks: ``[T, n]`` the clicks walked in each step (distance only).
        fallen: ``[T, n]`` the step fell.
        states: ``[T + 1, n]`` the measured joint states, from the start.
    """

    reward: np.ndarray
    clicks: np.ndarray
    fallen: np.ndarray
    states: np.ndarray

    @property
    def speed(self) -> np.ndarray:
        """``[n]`` clicks walked per step (distance only), summed in order as the odometer
        sums them."""
        return np.cumsum(self.clicks, axis=0)[-1] / len(self.clicks)

    @property
    def falls(self) -> np.ndarray:
        """``[n]`` steps that fell."""
        return self.fallen.sum(axis=0)


def tripod_policy(model: HexapodModel) -> np.ndarray:
    """``[n_states]`` the joint policy that steps through the tripod cycle
    (:func:`~hexapod_envs.analysis.tripod_cycle`: ``ABDDCC`` with 4 zones) on its states and is
    the kinematic optimum's policy elsewhere."""
    cycle = tripod_cycle(model)
    zones = model.decode_state(cycle)
    policy = solve_average_reward(model).policy.copy()
    policy[cycle] = model.encode_action(model.basis_actions(zones, np.roll(zones, -1, axis=0)))
    return policy


def walk(
    model: HexapodModel,
    policy: np.ndarray,
    steps: int,
    *,
    params: PhysicsParams | None = None,
    init=None,
    robots: int = 1,
    seed: int = 0,
) -> Walk:
    """Walk ``robots`` robots from ``init`` (the model's by default) under the joint ``policy``
    for ``steps`` steps (:func:`walk_robots`), every draw from ``seed``."""
    batch = PhysicsRobotBatch(model, robots, params)
    rng = np.random.default_rng(check.seed("seed", seed))
    batch.reset(rng, init)
    return walk_robots(batch, policy, steps, rng)


def walk_robots(
    robots: PhysicsRobotBatch,
    policy: np.ndarray,
    steps: int,
    rng: np.random.Generator,
    *,
    on_frame: Callable[[], None] | None = None,
    frames: int = 1,
) -> Walk:
    """Step ``robots`` from where they are for ``steps`` steps, every robot under the joint
    ``policy`` (``[n_states]`` joint actions) or robot ``i`` under ``policy[i]`` (``[robots.n,
    n_states]``), every draw from ``rng``; ``on_frame`` and ``frames`` as in
    :meth:`PhysicsRobotBatch.step` (rendering changes nothing in the physics)."""
    model = robots.model
    shape = (model.n_states,) if np.ndim(policy) == 1 else (robots.n, model.n_states)
    policy = check.index_array("policy", policy, shape, model.n_joint_actions)
    check.integer("steps", steps, 1)
    policies, rows = np.broadcast_to(policy, (robots.n, model.n_states)), np.arange(robots.n)
    states = [robots.state.copy()]
    reward, clicks, fallen = [], [], []
    for _ in range(steps):
        outcome = robots.step_joint(
            policies[rows, robots.state], rng, on_frame=on_frame, frames=frames
        )
        reward.append(outcome.reward)
        clicks.append(outcome.clicks)
        fallen.append(outcome.fallen)
        states.append(robots.state.copy())
    return Walk(np.array(reward), np.array(clicks), np.array(fallen), np.array(states))
