"""The exact optimum of an env variant, by dynamic programming on its joint MDP.

Prints the optimal average speed (clicks per step, the fall penalty included: the physical limit
every learner is scored against), the best return of one episode, and the gait of the optimal
policy from the initial state: its limit cycle and its gait diagram. The policy is optimal for the
average speed, which the steps before its cycle (the transient) do not change; where there are
such steps the optimal cycle is shown as well, transient-free, from its best start. With p_fail > 0
the policy is optimal in expectation; the diagrams show it without action failures. For a
physics env (KafkaPhysics) it is the optimum of the kinematic model of its legs, which says so:
the body's own options (friction, timestep) do not enter it.

The exact solver takes variants of up to 2 ** 26 (joint state, joint action) entries: every variant
of up to 4 pairs with the cyclic basis, and 5 pairs with 3 zones (59049 states x 1024 joint
actions: about a minute and 250 MB); larger ones are refused, saying so.
"""

from __future__ import annotations

import argparse

import numpy as np

from benchmarks.commands import common
from benchmarks.display import cycle_summary, entered_cycle

HELP = "the DP optimum of an env variant and the gait of the optimal policy"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    common.add_env(parser)
    common.add_gait(parser)


def run(args: argparse.Namespace) -> int:
    from hexapod_envs import analysis
    from hexapod_envs.rendering import policy_gait

    env, model = common.make_hexapod_env(args.env, common.env_options(args), "optimal")
    if not analysis.solvable(model):
        raise ValueError(f"--env {args.env}: {analysis.unsolvable_reason(model)}")
    start = common.initial_zones(model, args.init, args.seed)
    slow = not model.compilable  # bars where the solver compiles its own tables (seconds on)
    solution = analysis.solve_average_reward(model, progress_bar=slow)
    where = "averaged over the initial states" if model.init is None else "from the initial state"
    print(f"{args.env} {common.env_options(args) or ''}".rstrip())
    label = common.model_label(env, common.env_options(args), "the optimum below")
    if label is not None:
        print(label)
    print(f"optimal average speed: {solution.gain_from(None):.4f} clicks/step ({where})")
    low, high = solution.gain.min(), solution.max_gain
    if high - low > 1e-6:
        print(f"  over all joint states: from {low:.4f} to {high:.4f} clicks/step")
    horizon = env.max_cycles
    best = analysis.best_return(model, None, horizon, progress_bar=slow)
    print(f"best return of an episode ({horizon} steps): {best:.4f}")
    entered = entered_cycle(model, solution.policy, start)
    print(cycle_summary(model, solution.policy, start, entered))
    transient, falls, best_start = _transient(model, solution, entered)
    if transient:
        print(
            f"the optimal policy from {start}: its first {transient} step(s), before its cycle, "
            "are a transient that the average speed does not count, so they are not optimised "
            f"({'no fall' if not falls else f'{falls} fall(s)'} here)"
        )
    print(policy_gait(model, solution.policy, start, args.gait_steps))
    if transient:
        print(
            f"the optimal cycle, transient-free, from its best start {best_start} (the highest "
            "bias on it):"
        )
        print(policy_gait(model, solution.policy, best_start, args.gait_steps))
    return 0


def _transient(model, solution, entered) -> tuple[int, int, str]:
    """``(steps before the cycle, falls in them, the cycle's state of highest bias)`` of the
    optimal policy, from its :func:`~benchmarks.display.entered_cycle`."""
    path, cycle, transient = entered
    zones = model.decode_state(path[: transient + 1])
    _, _, fallen = model.step(zones[:-1], model.decode_action(solution.policy[path[:transient]]))
    best = cycle[np.argmax(solution.bias[cycle])]
    return transient, int(fallen.sum()), model.discretization.format(model.decode_state(best))
