"""Exact analysis of the model: the optimum by dynamic programming, the attractors of
deterministic controllers, gait classification, the mirror-symmetry bound and basin portraits."""

from hexapod_envs.analysis.attractors import (
    basin_sizes,
    cycle_from,
    cycle_means,
    is_cycle,
    joint_policy_from_tables,
    limit_cycles,
    policy_step,
    reach_fraction,
    settle,
    successors,
    trajectory,
)
from hexapod_envs.analysis.gaits import GaitReport, classify_cycle, tripod_cycle, tripod_policy
from hexapod_envs.analysis.optimal import (
    OptimalSolution,
    best_return,
    expected_reward,
    failure_kernel,
    optimal_gain,
    solvable,
    solve_average_reward,
    unsolvable_reason,
)
from hexapod_envs.analysis.portrait import basin_portrait
from hexapod_envs.analysis.symmetry import (
    mirror_action,
    mirror_state,
    mirrored_leg_tables,
    symmetric_states,
    symmetry_bound,
)

__all__ = [
    "GaitReport",
    "OptimalSolution",
    "basin_portrait",
    "basin_sizes",
    "best_return",
    "classify_cycle",
    "cycle_from",
    "cycle_means",
    "expected_reward",
    "failure_kernel",
    "is_cycle",
    "joint_policy_from_tables",
    "limit_cycles",
    "mirror_action",
    "mirror_state",
    "mirrored_leg_tables",
    "optimal_gain",
    "policy_step",
    "reach_fraction",
    "settle",
    "solvable",
    "solve_average_reward",
    "successors",
    "symmetric_states",
    "symmetry_bound",
    "trajectory",
    "tripod_cycle",
    "tripod_policy",
    "unsolvable_reason",
]
