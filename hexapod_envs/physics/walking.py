"""Robots walking a joint policy in physics: the measure of a controller on the body."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hexapod_envs import validation as check
from hexapod_envs.analysis import solve_average_reward, tripod_cycle
from hexapod_envs.model import HexapodModel
from hexapod_envs.physics.params import PhysicsParams
from hexapod_envs.physics.robots import PhysicsRobotBatch


@dataclass(frozen=True)
class Walk:
    """What ``robots`` robots did in ``steps`` decision steps.

    Attributes:
        speed: ``[robots]`` clicks walked per step (distance only).
        reward: ``[robots]`` reward per step (fall penalties included).
        falls: ``[robots]`` steps that fell.
        states: ``[steps + 1, robots]`` the measured joint states, from the start.
    """

    speed: np.ndarray
    reward: np.ndarray
    falls: np.ndarray
    states: np.ndarray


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
    (``[n_states]`` joint actions) for ``steps`` steps, every draw from ``seed``."""
    policy = check.index_array("policy", policy, (model.n_states,), model.n_joint_actions)
    check.integer("steps", steps, 1)
    batch = PhysicsRobotBatch(model, robots, params)
    rng = np.random.default_rng(check.seed("seed", seed))
    batch.reset(rng, init)
    states = [batch.state.copy()]
    reward, falls = np.zeros(robots), np.zeros(robots, dtype=np.int64)
    for _ in range(steps):
        outcome = batch.step_joint(policy[batch.state], rng)
        reward += outcome.reward
        falls += outcome.fallen
        states.append(batch.state.copy())
    return Walk(batch.odometer / steps, reward / steps, falls, np.array(states))
