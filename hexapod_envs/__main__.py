"""``python -m hexapod_envs``: the physical limits of the paper's two robots, computed exactly.

Prints the optimal speed of Kafka (3 zones) and Cruse (4 zones) by dynamic programming, Kafka's
optimal gait from ``BCBCBC`` and the 4-zone ``ABDDCC`` tripod as gait diagrams, and the
mirror-symmetry bound on the GA's fitness.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Sequence

import numpy as np

from hexapod_envs import analysis
from hexapod_envs.config import HexapodConfig
from hexapod_envs.model import HexapodModel
from hexapod_envs.presets import PRESETS
from hexapod_envs.rendering import gait_diagram

MORE = (
    "More: `hexapod --help` (training, sweeps, the paper's reproduction, the optimum of any "
    "variant) and the README."
)


def _diagram(model: HexapodModel, cycle: np.ndarray, repeats: int = 2) -> str:
    """The gait diagram of ``repeats`` rounds of a cycle, back to its first state."""
    states = np.concatenate([np.tile(cycle, repeats), cycle[:1]])
    report = analysis.classify_cycle(model, cycle)
    kind = "tripod" if report.is_tripod else "not a tripod"
    header = (
        f"period {report.period}, {report.speed:.1f} clicks/step, {report.falls} falls per cycle, "
        f"duty factor {report.duty_factor.mean():.2f}, {kind}"
    )
    diagram = gait_diagram(model.discretization, model.morphology.names, model.decode_state(states))
    return f"{header}\n{diagram}"


def main(argv: Sequence[str] = ()) -> None:
    """Print the figures (``argv``: the command line's arguments; only ``--help`` is taken)."""
    parser = argparse.ArgumentParser(
        prog="python -m hexapod_envs",
        description=__doc__.split("\n\n", 1)[1].replace("``", "'"),
        epilog=MORE,
    )
    parser.parse_args(list(argv))
    for name in ("Kafka", "Cruse"):
        model = HexapodModel(HexapodConfig(**PRESETS[name].kwargs))
        start = time.perf_counter()
        model.tables  # noqa: B018 (compile once, outside the timing of the DP)
        compiled = time.perf_counter() - start
        solution = analysis.solve_average_reward(model)
        solved = time.perf_counter() - start - compiled
        print(
            f"{name} ({model.n_zones} zones, {model.n_states} joint states x "
            f"{model.n_joint_actions} joint actions): optimal {solution.gain.min():.3f} "
            f"clicks/step from every state (tables {compiled:.2f} s, dynamic programming "
            f"{solved:.2f} s: {solution.iterations} sweeps of relative value iteration)"
        )
        if name == "Kafka":
            s0 = model.encode_state(model.parse_init("BCBCBC"))
            cycle = analysis.cycle_from(analysis.successors(model, solution.policy), int(s0))
            print(f"  best 10-step return from BCBCBC: {analysis.best_return(model, s0, 10):.1f}")
            print(f"optimal cycle from BCBCBC: {_diagram(model, cycle)}\n")
        else:
            bound = analysis.symmetry_bound(model)
            symmetric = model.n_states - round(bound * model.n_states)
            print(
                f"  {symmetric} mirror-symmetric joint states: mirrored shared tables reach the "
                f"tripod from at most {bound:.4%} of starts"
            )
            print(f"the ABDDCC tripod: {_diagram(model, analysis.tripod_cycle(model))}")
    print(f"\n{MORE}")


if __name__ == "__main__":
    main(sys.argv[1:])
