"""Environment throughput: the PettingZoo parallel env (steps/s) and the per-leg batch env
(robot-steps/s), against a floor measured in the same run: a bare numpy gather of the compiled
transition table, ``state = next_state[state, action]``, over the same number of robots.

Actions are valid and drawn before timing (a bank cycled through), every measurement is warmed up
first and the best of ``--repeats`` timings is reported.

    python benchmarks/env_throughput.py [--num-envs 4096] [--steps 200] [--parallel-steps 20000]
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable

import numpy as np

from hexapod_envs.parallel import HexapodParallelEnv
from hexapod_envs.presets import PRESETS
from hexapod_envs.vector import HexapodBatchEnv

BANK = 64
"""Distinct pre-drawn action sets cycled through while timing."""


def best_time(run: Callable[[int], None], steps: int, warmup: int, repeats: int) -> float:
    """The best wall time of ``run(steps)`` over ``repeats`` timings, after ``run(warmup)``."""
    run(warmup)
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        run(steps)
        times.append(time.perf_counter() - start)
    return min(times)


def parallel_runner(seed: int) -> Callable[[int], None]:
    """Steps the Kafka parallel env with random valid actions, resetting at each episode's end."""
    preset = PRESETS["Kafka"]
    env = HexapodParallelEnv(max_cycles=preset.max_cycles, **preset.kwargs)
    rng = np.random.default_rng(seed)
    agents = env.possible_agents
    n_actions = [env.action_space(agent).n for agent in agents]
    bank = [
        {agent: int(rng.integers(n)) for agent, n in zip(agents, n_actions, strict=True)}
        for _ in range(BANK)
    ]
    env.reset(seed=seed)

    def run(steps: int) -> None:
        for t in range(steps):
            if not env.agents:
                env.reset()
            env.step(bank[t % BANK])

    return run


def batch_runner(num_envs: int, p_fail: float, seed: int) -> tuple[HexapodBatchEnv, Callable]:
    """Steps the per-leg batch env (3 zones, full coupling) with random valid leg actions."""
    env = HexapodBatchEnv(
        num_envs=num_envs, max_episode_steps=100, zones=3, coupling="full", p_fail=p_fail
    )
    rng = np.random.default_rng(seed)
    bank = rng.integers(0, env.n_actions, size=(BANK, num_envs, env.n_legs))
    env.reset(seed=seed)

    def run(steps: int) -> None:
        for t in range(steps):
            env.step(bank[t % BANK])

    return env, run


def gather_runner(env: HexapodBatchEnv, seed: int) -> Callable[[int], None]:
    """The floor: one gather of the compiled joint table per step, no noise, no bookkeeping."""
    next_state = env.model.tables.next_state
    rng = np.random.default_rng(seed)
    bank = rng.integers(0, env.model.n_joint_actions, size=(BANK, env.num_envs))
    state = rng.integers(0, env.model.n_states, size=env.num_envs)

    def run(steps: int) -> None:
        nonlocal state
        for t in range(steps):
            state = next_state[state, bank[t % BANK]]

    return run


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--num-envs", type=int, default=4096, help="robots in the batch env")
    parser.add_argument("--p-fail", type=float, default=0.1, help="action noise of the batch env")
    parser.add_argument("--steps", type=int, default=200, help="timed batch steps")
    parser.add_argument("--parallel-steps", type=int, default=20000, help="timed parallel steps")
    parser.add_argument("--warmup-fraction", type=float, default=0.2, help="warm-up, of steps")
    parser.add_argument("--repeats", type=int, default=3, help="timings; the best is reported")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)

    def warmup(steps: int) -> int:
        return max(1, int(steps * args.warmup_fraction))

    parallel_time = best_time(
        parallel_runner(args.seed), args.parallel_steps, warmup(args.parallel_steps), args.repeats
    )
    parallel_rate = args.parallel_steps / parallel_time
    print(f"parallel env (Kafka, random actions): {parallel_rate:14,.0f} steps/s")

    env, run_batch = batch_runner(args.num_envs, args.p_fail, args.seed)
    robot_steps = args.num_envs * args.steps
    batch_time = best_time(run_batch, args.steps, warmup(args.steps), args.repeats)
    floor_time = best_time(
        gather_runner(env, args.seed), args.steps, warmup(args.steps), args.repeats
    )
    batch_rate, floor_rate = robot_steps / batch_time, robot_steps / floor_time
    label = f"N={args.num_envs}, 3 zones full, p_fail={args.p_fail}"
    print(f"HexapodBatchEnv ({label}): {batch_rate:14,.0f} robot-steps/s")
    floor = f"floor, numpy gather next_state[s, a] (N={args.num_envs})"
    print(f"{floor}: {floor_rate:14,.0f} robot-steps/s")
    print(f"batch env / floor: {batch_rate / floor_rate:.3f}")


if __name__ == "__main__":
    main()
