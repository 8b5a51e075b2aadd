"""Throughput rows of the continuous face of the MuJoCo body.

- the ``KafkaPhysicsContinuous`` parallel env taking random actions at the discrete face's
  control period (0.3 s), in control steps per second, against the discrete ``KafkaPhysics``
  env's decision steps per second in the same run (target: at least 0.8x);
- simulated seconds per wall second, random actions, one thread: the continuous central env at a
  0.048 s control period (12 substeps, about Gymnasium Ant-v5's 0.05 s ``dt``) against
  Gymnasium's ``Ant-v5``, and the continuous parallel env at the same period against
  MaMuJoCo's ``Ant 2x4`` (``gymnasium_robotics.mamujoco_v1``), each reported beside the other.
  A comparison whose library is not installed (``gymnasium[mujoco]``, ``gymnasium-robotics``)
  is skipped with a line saying so.

:func:`rows` are every one of them, as ``hexapod throughput`` shows them.
"""

from __future__ import annotations

from collections.abc import Callable

import gymnasium as gym
import numpy as np

from benchmarks.throughput.timing import BANK, Row, best_times, parallel_steps
from hexapod_envs import kafka_physics_continuous_v0, kafka_physics_v0
from hexapod_envs.physics.continuous import PhysicsContinuousCentralEnv

ANT_PERIOD = 0.048
"""The continuous face's control period beside Ant's ``dt`` (0.05 s): 12 substeps of 4 ms."""


def _box_bank(space: gym.spaces.Box, rng: np.random.Generator) -> list[np.ndarray]:
    """Draw :data:`BANK` uniform actions of ``space`` from ``rng``."""
    low, high = space.low, space.high
    return [rng.uniform(low, high).astype(space.dtype) for _ in range(BANK)]


def _parallel_bank(env, seed: int) -> list[dict]:
    """Draw :data:`BANK` dicts of uniform actions of every agent of a parallel env."""
    rng = np.random.default_rng(seed)
    banks = {agent: _box_bank(env.action_space(agent), rng) for agent in env.possible_agents}
    return [{agent: banks[agent][k] for agent in env.possible_agents} for k in range(BANK)]


def gym_steps(env: gym.Env, seed: int) -> Callable[[int], None]:
    """Return ``run(steps)``: ``env`` (reset with ``seed`` now) takes ``steps`` uniform random
    actions, reset when its episode ends."""
    bank = _box_bank(env.action_space, np.random.default_rng(seed))
    env.reset(seed=seed)

    def run(steps: int) -> None:
        for t in range(steps):
            _, _, terminated, truncated, _ = env.step(bank[t % BANK])
            if terminated or truncated:
                env.reset()

    return run


def mamujoco_steps(env, seed: int) -> Callable[[int], None]:
    """Return ``run(steps)`` of a MaMuJoCo parallel env: uniform actions, reset when its episode
    ends (any agent terminated or truncated)."""
    bank = _parallel_bank(env, seed)
    env.reset(seed=seed)

    def run(steps: int) -> None:
        for t in range(steps):
            _, _, terminations, truncations, _ = env.step(bank[t % BANK])
            if any(terminations.values()) or any(truncations.values()):
                env.reset()

    return run


def face_ratio_row(steps: int, repeats: int, seed: int = 0) -> Row:
    """Time the continuous parallel env against the discrete one at the same control period."""
    continuous = kafka_physics_continuous_v0.parallel_env()
    discrete = kafka_physics_v0.parallel_env()
    rng = np.random.default_rng(seed)
    joint = rng.integers(0, discrete.model.n_actions, size=(BANK, discrete.model.n_legs))
    discrete_bank = [
        dict(zip(discrete.possible_agents, row.tolist(), strict=True)) for row in joint
    ]
    times = best_times(
        [
            parallel_steps(continuous, _parallel_bank(continuous, seed), seed),
            parallel_steps(discrete, discrete_bank, seed),
        ],
        steps,
        repeats,
    )
    rate, floor = steps / times[0], steps / times[1]
    return Row.against(
        "continuous physics env, KafkaPhysicsContinuous (3 pairs, 0.3 s control period), random "
        "actions, one thread, vs the discrete KafkaPhysics env's decisions",
        rate,
        "steps/s",
        floor,
        0.8,
        "the discrete face's decisions/s",
    )


def _simulated_row(label: str, seconds: float, reference: str, reference_seconds: float) -> Row:
    return Row(
        f"{label}, vs {reference}",
        seconds,
        "simulated s/s",
        reference_seconds,
        seconds / reference_seconds,
        f"reported beside {reference}",
        True,
    )


def simulated_time_rows(
    steps: int, repeats: int, seed: int = 0, say: Callable[[str], None] = print
) -> list[Row]:
    """Measure the simulated seconds per wall second of the continuous faces beside Ant-v5 and
    MaMuJoCo's Ant 2x4; ``say`` gets the line of each comparison skipped for want of its
    library."""
    rows = []
    try:
        ant = gym.make("Ant-v5")
    except (ImportError, gym.error.DependencyNotInstalled) as missing:
        say(f"skipped: the Ant-v5 comparison needs gymnasium[mujoco] ({missing})")
    else:
        central = PhysicsContinuousCentralEnv(control_period=ANT_PERIOD, init="BCBCBC")
        central = gym.wrappers.TimeLimit(central, 1000)
        taken = best_times([gym_steps(central, seed), gym_steps(ant, seed)], steps, repeats)
        rows.append(
            _simulated_row(
                f"continuous central env (3 pairs, {ANT_PERIOD} s control period), random actions",
                steps * ANT_PERIOD / taken[0],
                "Gymnasium Ant-v5",
                steps * ant.unwrapped.dt / taken[1],
            )
        )
    try:
        from gymnasium_robotics import mamujoco_v1
    except ImportError as missing:
        say(f"skipped: the MaMuJoCo Ant 2x4 comparison needs gymnasium-robotics ({missing})")
        return rows
    mamujoco = mamujoco_v1.parallel_env("Ant", "2x4")
    parallel = kafka_physics_continuous_v0.parallel_env(control_period=ANT_PERIOD, max_cycles=1000)
    taken = best_times(
        [
            parallel_steps(parallel, _parallel_bank(parallel, seed), seed),
            mamujoco_steps(mamujoco, seed),
        ],
        steps,
        repeats,
    )
    rows.append(
        _simulated_row(
            f"continuous parallel env (3 pairs, {ANT_PERIOD} s control period), random actions",
            steps * ANT_PERIOD / taken[0],
            "MaMuJoCo Ant 2x4",
            steps * mamujoco.unwrapped.single_agent_env.unwrapped.dt / taken[1],
        )
    )
    return rows


def rows(quick: bool = False, seed: int = 0) -> list[Row]:
    """Measure every row (``quick``: shorter timings, rougher figures)."""
    repeats = 2 if quick else 5
    measured = [face_ratio_row(200 if quick else 600, repeats, seed)]
    return measured + simulated_time_rows(300 if quick else 2000, repeats, seed)
