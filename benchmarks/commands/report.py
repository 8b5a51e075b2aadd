"""Aggregate a results file into tables and plots.

Runs that differ only in their seed form a group. Writes, to --out:

    summary.md   per group: the mean of each metric over the seeds, with a bootstrap interval
    summary.csv  the same, a column per metric and bound
    runs.csv     every run: its key, parameters, seed, metrics and timing
    curves.png   learning curves: per env variant, the mean curve of each learner, shaded interval
    speeds.png   final speed per env variant: each learner's distribution over seeds, DP optimum

and prints summary.md. Metrics (clicks): speed (distance per step of the greedy controller),
reward_rate (the same less fall penalties), speed_ratio (reward_rate / DP optimum), greedy_return
(return of an episode), return_ratio (over the DP best return), fall_rate (falls per step).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from benchmarks.commands.common import add_seed, existing_file, output_directory
from benchmarks.sweep import aggregate, plots
from benchmarks.sweep.results import read_rows
from hexapod_envs.files import write_atomically

HELP = "aggregate a results file into Markdown / CSV tables and plots"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("results", metavar="RESULTS", help="a results file written by sweep")
    parser.add_argument(
        "--out", metavar="DIR", help="output directory (default: RESULTS without its suffix)"
    )
    parser.add_argument(
        "--metrics",
        nargs="+",
        default=list(aggregate.METRICS),
        metavar="METRIC",
        help="the metrics of the summary tables",
    )
    parser.add_argument(
        "--confidence", type=float, default=0.95, help="level of the bootstrap intervals"
    )
    add_seed(parser, "seed of the bootstrap resampling (the intervals are reproducible)")


def _write_text(path: Path, text: str) -> None:
    data = text.encode()
    write_atomically(path, lambda file: file.write(data))


def run(args: argparse.Namespace) -> int:
    if not 0 < args.confidence < 1:
        raise ValueError(f"--confidence: expected a number in (0, 1), got {args.confidence}")
    path = existing_file(args.results, "RESULTS")
    runs = aggregate.runs_of(read_rows(path))
    if not runs:
        raise ValueError(f"RESULTS {path}: holds no runs")
    known = sorted({m for run in runs for m in run.metrics})
    unknown = [m for m in args.metrics if m not in known]
    if unknown:
        raise ValueError(f"--metrics: unknown metric(s) {unknown}; the results have {known}")
    out = output_directory(args.out or path.with_suffix(""))
    table = aggregate.summarise(runs, args.metrics, args.seed, args.confidence)
    markdown = aggregate.summary_markdown(table, args.metrics, args.confidence)
    _write_text(out / "summary.md", markdown)
    _write_text(out / "summary.csv", aggregate.summary_csv(table, args.metrics))
    _write_text(out / "runs.csv", aggregate.runs_csv(runs))
    plots.save_png(plots.learning_curves(runs, args.seed, args.confidence), out / "curves.png")
    plots.save_png(plots.final_speeds(runs), out / "speeds.png")
    print(markdown)
    print(f"{len(runs)} runs in {len(table)} groups; tables and plots in {out}/")
    return 0
