"""How fast the envs, the batched learners and the GA are, each against a floor measured in the
same run, and the MuJoCo body's gaits, speed and agreement with the kinematic model (see
:mod:`benchmarks.throughput`). Prints one table and writes it as JSON (``--out``/throughput.json).

None of this is a unit test: timings depend on the machine. Run it on an idle one, with numpy's
threads pinned if you compare runs (``OMP_NUM_THREADS=1``).
"""

from __future__ import annotations

import argparse

from benchmarks.commands.common import add_seed, output_directory

FILE = "throughput.json"
"""The file in ``--out`` the table is written to."""

HELP = "throughput of the envs, batched learners and GA, as ratios to floors"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--out",
        default=".",
        metavar="DIR",
        help=f"output directory (the table is written there as JSON, {FILE})",
    )
    parser.add_argument(
        "--quick",
        action="store_true",
        help="a smaller effort: fewer repeats and shorter timings (rougher figures)",
    )
    parser.add_argument(
        "--skip-pettingzoo-benchmark",
        action="store_true",
        help="skip pettingzoo.test.performance_benchmark (it always runs for 5 s)",
    )
    parser.add_argument(
        "--skip-physics",
        action="store_true",
        help="skip the MuJoCo body's rows (about a minute; half with --quick)",
    )
    add_seed(parser, "seed of the actions and genomes timed")


def run(args: argparse.Namespace) -> int:
    from benchmarks.throughput import report

    out = output_directory(args.out, "--out", [FILE]) / FILE
    rows = report.measure(
        args.quick, args.seed, not args.skip_pettingzoo_benchmark, not args.skip_physics
    )
    print(report.table(rows))
    report.write_json(rows, out)
    print(f"written to {out}")
    return 0
