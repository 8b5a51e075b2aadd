"""Reproduce the paper (Barfoot, Earon & D'Eleuterio) end to end, on the simulated treadmill.

Runs, in order: Figure 3 (a GA evolves phi_tripod on Cruse until it reaches the tripod from the
symmetry bound 4032/4096 = 98.4% of the initial conditions, or its generation cap), Figure 5
(cooperative Q-learning on Kafka: 300 episodes of 10 steps from BCBCBC, the paper's linear
p_explore), Figure 6 (gait diagrams of four 100-step windows of that run), the baselines (the same
experiment for every per-step learner over --n-seeds seeds) and the report. Writes, to --out:

    report.md             each figure and number beside the paper's claim, with commentary
    results.json          the headline numbers
    figure3_gait.png/.txt phi_tripod's gait diagram from a random initial condition
    figure3_portrait.png  its attractor basin portrait
    figure3_fitness.*     the GA's best and mean fitness per generation (CSV, PNG)
    figure3_controller.json  phi_tripod (hexapod show reads it with --env Cruse)
    figure5.png           odometer, its cubic slope and p_explore against time
    figure5_steps.csv     the run, step by step
    figure6.png, figure6_gaits.txt  the four windows' gait diagrams
    baselines.md/.csv     the comparison table; baselines_runs.csv every run

The same --seed gives the same files. The full run takes 5 to 15 minutes on 2 cores, by the
machine; --quick about a minute.
"""

from __future__ import annotations

import argparse
import os
import sys
import time

from benchmarks.commands.common import add_seed, count, output_directory

HELP = "the paper end to end: figures, tables and a report beside the paper's"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--out", default="reproduction", metavar="DIR", help="output directory")
    budget = parser.add_mutually_exclusive_group()
    budget.add_argument(
        "--quick",
        action="store_true",
        help="a smaller budget, about a minute: GA capped at 100 generations, 3 seeds per "
        "baseline, the DQNs 1 seed of 1000 steps",
    )
    budget.add_argument(
        "--smoke",
        action="store_true",
        help="a budget of seconds for tests: the real code path, numbers too small to mean "
        "anything",
    )
    add_seed(parser, "the seed everything random derives from")
    parser.add_argument(
        "--n-seeds",
        dest="seeds",
        type=count,
        metavar="K",
        help="seeds per learner in the baselines (default: 20; 3 with --quick; the DQNs get at "
        "most 10, 1 with --quick)",
    )
    parser.add_argument(
        "--workers",
        type=count,
        metavar="N",
        help="processes for the baselines (default: one per CPU); changes no result",
    )


def run(args: argparse.Namespace) -> int:
    from benchmarks.reproduce.budgets import BUDGETS
    from benchmarks.reproduce.pipeline import reproduce

    out = output_directory(args.out)
    budget = BUDGETS["quick" if args.quick else "smoke" if args.smoke else "full"]
    seeds = args.seeds or budget.seeds
    start = time.perf_counter()
    data = reproduce(out, budget, args.seed, seeds, args.workers or os.cpu_count() or 1)
    seconds = time.perf_counter() - start
    fig3, fig5 = data["figure3"], data["figure5"]
    coop = data["baselines"]["cooperative_q"]["return_ratio"]
    print(
        f"Figure 3: phi_tripod reaches the tripod from {fig3['reach_states']}/"
        f"{fig3['joint_states']} initial conditions ({100 * fig3['reach_fraction']:.2f}%; paper "
        f"98.4%) after {fig3['generations']} generations"
    )
    print(
        f"Figure 5: cooperative Q-learning ends at {fig5['final_slope']:.2f} clicks/step (cubic "
        f"slope), greedy {fig5['greedy_speed']:.2f}; tripod {fig5['tripod_speed']:g} (paper: "
        "around 6)"
    )
    print(
        f"Baselines: cooperative Q-learning's greedy return is {coop['mean']:.3f} "
        f"[{coop['low']:.3f}, {coop['high']:.3f}] of the optimum over {seeds} seeds"
    )
    written = f"wrote {out}/report.md and {len(data['files']) - 1} other files"
    print(f"{written} in {seconds:.1f} s", file=sys.stderr)
    return 0
