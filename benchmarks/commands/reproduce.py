"""Reproduce the paper (Barfoot, Earon & D'Eleuterio) end to end, on the simulated treadmill.

Runs: Figure 3 (a GA evolves phi_tripod on Cruse until it reaches the tripod from the symmetry
bound 4032/4096 = 98.4% of the initial conditions, or its generation cap; then six unshared tables
go past the bound), Figure 5 (cooperative Q-learning on Kafka: 300 episodes of 10 steps from
BCBCBC, the paper's linear p_explore), Figure 6 (gait diagrams of four 100-step windows of that
run), the baselines (the same experiment for every per-step learner over --n-seeds seeds, the
Stable-Baselines3 DQNs included), the share of 200 seeds whose greedy controller is optimal (every
tabular learner, Kafka and Cruse), the sensitivity of cooperative Q-learning to what the paper
leaves open and a TPE search over all of it at once, the learners under noise and damage and a
training protocol that keeps walking under action failures, the same on the MuJoCo body (the
tripods, the experiment learned on the body, the baselines' tables walked there, where the two
disagree), and the report. Writes, to --out:

    report.md             each figure and number beside the paper's claim, with commentary
    results.json          the headline numbers
    figure3_*             phi_tripod: gait diagram, basin portrait, fitness per generation,
                          the controller (hexapod show reads it with --env Cruse)
    beyond_*              the unshared controller that reaches the tripod from every start
    figure5.png, figure5_steps.csv   odometer, its cubic slope and p_explore, step by step
    figure6.png, figure6_gaits.txt   the four windows' gait diagrams
    baselines.*, baselines_*.png     the comparison table, every run, curves and scores
    seeds_at_optimum.*    the share of seeds at the optimum per learner, with intervals
    sensitivity.csv/.png  cooperative Q-learning under each setting the paper leaves open
    search.*              the TPE search's trials, one row each, and its figure
    damage.md/.png        the learners with p_fail 0.1 and with one leg stuck
    noise.*               under p_fail 0.1: the protocols' long-run rewards per seed, their traps
    physics*              the MuJoCo body: the comparison table and every controller on the model
                          and on the body, scores, learning curves on the body, the tripods' gait
                          diagrams as the body measures them, a GIF of the DP tripod
    body_seeds.*          the experiment learned on the body: every learner's seeds at a glance
    continuous_*          opt-in (--with continuous): discrete and continuous learners on both
                          faces of the body, treadmill and ground: runs, curves
    deep_baselines*       opt-in (--with deep_baselines): env steps to 0.9 of the optimum of the
                          deep learners beside the tabular ones: table, runs, curves

Each experiment is a module of benchmarks.reproduce.experiments; the opt-in ones (continuous,
deep_baselines) run when named with --with, and --only runs just the experiments it names (and
those they need). The baselines run the package's own learners only (whatever plug-ins are
installed), and the learners --algo names besides. While a run writes into --out, the folder holds
INCOMPLETE (written first, removed last): a folder with it is a run interrupted or failed, whose
files may mix two runs. A re-run does not resume: it writes every file again.

The same --seed gives the same files, whatever --workers. The run ends with the CPU and wall
seconds of each experiment.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

from benchmarks.commands.common import add_seed, count, output_directory

HELP = "the paper end to end: figures, tables and a report beside the paper's"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--out", default="reproduction", metavar="DIR", help="output directory")
    effort = parser.add_mutually_exclusive_group()
    effort.add_argument(
        "--quick",
        action="store_true",
        help="a smaller effort, a fraction of the full run's time: the GA capped at 20 "
        "generations, 5 seeds per tabular learner, one DQN run of 500 steps each, 20 seeds per "
        "sensitivity setting, one under noise and damage; on the MuJoCo body only the two "
        "tripods walking (nothing learned there, no GIF, no agreement)",
    )
    effort.add_argument(
        "--smoke",
        action="store_true",
        help="an effort of seconds for tests: the real code path, numbers too small to mean "
        "anything",
    )
    add_seed(parser, "the seed everything random derives from")
    parser.add_argument(
        "--n-seeds",
        type=count,
        metavar="K",
        help="seeds per learner in the baselines (default: 20; 5 with --quick; the DQNs get at "
        "most 10, 1 with --quick; at most 20 of them are learned on and walked on the MuJoCo "
        "body)",
    )
    chosen = parser.add_mutually_exclusive_group()
    chosen.add_argument(
        "--with",
        dest="with_ids",
        nargs="+",
        default=[],
        metavar="ID",
        help="opt-in experiments to run too, by id (an unknown id is an error listing the known "
        "ones)",
    )
    chosen.add_argument(
        "--only",
        dest="only_ids",
        nargs="+",
        metavar="ID",
        help="only these experiments, by id, and those they need (opt-in or not; an unknown id "
        "is an error listing the known ones)",
    )
    parser.add_argument(
        "--workers",
        type=count,
        metavar="N",
        help="processes for the experiments (default: one per CPU); changes no result",
    )
    parser.add_argument(
        "--algo",
        nargs="+",
        default=[],
        metavar="ALGO",
        help="learners the baselines run besides the package's own: names in "
        "agents.registry.LEARNERS (a plug-in's too), or 'module:Class'; their learn() must take a "
        "budget of steps",
    )


INCOMPLETE = "INCOMPLETE"
"""The file that marks an output folder whose run has not finished."""


def mark_incomplete(out: Path) -> Path:
    """Write ``out/INCOMPLETE`` (making ``out``), saying what it means; its path."""
    from benchmarks.files import write_text

    out.mkdir(parents=True, exist_ok=True)
    return write_text(
        out / INCOMPLETE,
        "A reproduction is writing into this folder, or was interrupted or failed: its files may "
        "mix two runs. The run removes this file once every file is written.\n",
    )


def run(args: argparse.Namespace) -> int:
    from benchmarks.reproduce import baselines
    from benchmarks.reproduce.experiments import select
    from benchmarks.reproduce.pipeline import reproduce

    experiments = select(args.with_ids, only=args.only_ids)
    out = output_directory(args.out)
    effort = "quick" if args.quick else "smoke" if args.smoke else "full"
    baselines.learners(args.algo)  # checked before any work
    workers = args.workers or os.cpu_count() or 1
    start = time.perf_counter()
    marker = mark_incomplete(out)
    try:
        data, times = reproduce(
            experiments, out, effort, args.seed, args.n_seeds, workers, args.algo, args.only_ids
        )
    except BaseException:
        remove_temporary_files(out)
        raise
    marker.unlink()
    elapsed = time.perf_counter() - start
    for line in headlines(data):
        print(line)
    print(times_table(times), file=sys.stderr)
    written = f"wrote {out}/report.md and {len(data['files']) - 1} other files"
    print(f"{written} in {elapsed:.1f} s", file=sys.stderr)
    return 0


def headlines(data: dict) -> list[str]:
    """Return the lines printed at the end of a run: Figure 3, Figure 5 and the baselines, those of
    them that ran."""
    lines = []
    if "figure3" in data:
        fig3 = data["figure3"]
        beyond = fig3["beyond"]
        lines.append(
            f"Figure 3: phi_tripod reaches the tripod from {fig3['reach_states']}/"
            f"{fig3['joint_states']} initial conditions ({100 * fig3['reach_fraction']:.2f}%; "
            f"paper 98.4%) after {fig3['generations']} generations; with six unshared tables "
            f"from {beyond['reach_states']}/{beyond['joint_states']}"
        )
    if "figure5" in data:
        fig5 = data["figure5"]
        lines.append(
            f"Figure 5: cooperative Q-learning ends at {fig5['final_slope']:.2f} clicks/step "
            f"(cubic slope), greedy {fig5['greedy_speed']:.2f}; tripod {fig5['tripod_speed']:g} "
            "(paper: around 6)"
        )
    if "baselines" in data:
        coop = data["baselines"]["cooperative_q"]
        ratio = coop["return_ratio"]
        lines.append(
            f"Baselines: cooperative Q-learning's greedy return is {ratio['mean']:.3f} "
            f"[{ratio['low']:.3f}, {ratio['high']:.3f}] of the optimum over {coop['seeds']} seeds"
        )
    return lines


def remove_temporary_files(out: Path) -> None:
    """Remove the temporary files that writes cut short left in ``out`` (a worker stopped
    mid-write leaves its ``.NAME.*.tmp``: :func:`hexapod_envs.files.write_atomically`)."""
    for path in out.glob(".*.tmp"):
        path.unlink(missing_ok=True)


def times_table(times: dict) -> str:
    """Seconds per experiment: CPU (its jobs' and its tables' and figures'), wall (the same as
    they ran: more than CPU when the machine was busy) and when it was done (wall, from the
    start)."""
    width = max(len(stage) for stage in [*times, "experiment"])
    lines = [f"{'experiment':<{width}}  CPU s  wall s  done at s"]
    lines += [
        f"{stage:<{width}}  {t.cpu:5.1f}  {t.wall:6.1f}  {t.done:9.1f}"
        for stage, t in times.items()
    ]
    total_cpu = sum(t.cpu for t in times.values())
    total_wall = sum(t.wall for t in times.values())
    lines.append(f"{'all':<{width}}  {total_cpu:5.1f}  {total_wall:6.1f}")
    return "\n".join(lines)
