"""The exact optimum of an env variant, by dynamic programming on its joint MDP.

Prints the optimal average speed (clicks per step, the fall penalty included: the physical limit
every learner is scored against), the best return of one episode, and the gait of the optimal
policy from the initial state: its limit cycle and its gait diagram. With p_fail > 0 the policy is
optimal in expectation; the diagram shows it without action failures.
"""

from __future__ import annotations

import argparse

import numpy as np

from benchmarks.commands.common import (
    add_env,
    add_gait_steps,
    add_seed,
    env_options,
    initial_zones,
    make_hexapod_env,
)
from benchmarks.display import cycle_summary

HELP = "the DP optimum of an env variant and the gait of the optimal policy"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_env(parser)
    parser.add_argument(
        "--init",
        metavar="ZONES",
        help="the initial zones of the gait shown (default: the env's init; for a random init, a "
        "state drawn with --seed)",
    )
    add_gait_steps(parser)
    add_seed(parser, "seed of the initial state drawn for an env with a random init")


def run(args: argparse.Namespace) -> int:
    from hexapod_envs.analysis import best_return, solve_average_reward
    from hexapod_envs.rendering import policy_gait

    env, model = make_hexapod_env(args.env, env_options(args), "optimal")
    start = initial_zones(model, args.init, args.seed)
    solution = solve_average_reward(model)
    states = np.arange(model.n_states) if model.init is None else model.encode_state(model.init)
    gain = float(np.mean(solution.gain[states]))
    where = "averaged over the initial states" if model.init is None else "from the initial state"
    print(f"{args.env} {env_options(args) or ''}".rstrip())
    print(f"optimal average speed: {gain:.4f} clicks/step ({where})")
    low, high = solution.gain.min(), solution.gain.max()
    if high - low > 1e-6:
        print(f"  over all joint states: from {low:.4f} to {high:.4f} clicks/step")
    horizon = env.max_cycles
    print(f"best return of an episode ({horizon} steps): {best_return(model, None, horizon):.4f}")
    print(cycle_summary(model, solution.policy, start))
    print(policy_gait(model, solution.policy, start, args.gait_steps))
    return 0
