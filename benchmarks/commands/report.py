"""Aggregate results into tables and plots: results files a sweep writes, the run.json files train
writes, or folders of either (every run.json and *.jsonl under them).

Runs that differ only in their seed form a group. Each run counts once: a row that repeats a run
already read (the same key, as when two results files were concatenated) is left out, and the
report says how many were. Writes, to --out:

    summary.md   per group: the mean of each metric over the seeds, with a bootstrap interval
    summary.csv  the same, a column per metric and bound
    runs.csv     every run: its key, parameters, seed, metrics and timing
    curves.png   learning curves: per env variant, the mean curve of each learner, shaded interval
    speeds.png   final speed per env variant: each learner's distribution over seeds, DP optimum

and prints summary.md. Metrics (clicks): speed (distance per step of the greedy controller),
reward_rate (the same less fall penalties), speed_ratio (reward_rate / DP optimum), greedy_return
(return of an episode), return_ratio (over the DP best return), fall_rate (falls per step).

Every row is checked when read: a bad one (blank, garbled, a field missing or of the wrong type,
an edited spec) is an error naming its file and line; --skip-bad-rows leaves such rows out and
says how many. The runs a sweep recorded as failed are listed, with their errors, under the
summary (and counted on standard error).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from benchmarks.commands.common import add_seed, output_directory
from benchmarks.files import write_text
from benchmarks.sweep import aggregate, plots
from benchmarks.sweep.results import BadRow, read_results
from hexapod_envs import validation as check

HELP = "aggregate results (a sweep's file, train's run.json files, folders) into tables and plots"

FILES = ("summary.md", "summary.csv", "runs.csv", "curves.png", "speeds.png")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "results",
        nargs="+",
        metavar="RESULTS",
        help="a results file a sweep wrote, a run.json train wrote, or a folder of them",
    )
    parser.add_argument(
        "--out",
        metavar="DIR",
        help="output directory (default: for one file, its path without its suffix; for one "
        "folder, FOLDER/report; required for several)",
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
    parser.add_argument(
        "--skip-bad-rows", action="store_true", help="leave bad rows out (saying how many)"
    )
    add_seed(parser, "seed of the bootstrap resampling (the intervals are reproducible)")


def _default_out(results: list[str]) -> Path:
    if len(results) > 1:
        raise ValueError("--out: give it for several RESULTS")
    path = Path(results[0])
    return path / "report" if path.is_dir() else path.with_suffix("")


def run(args: argparse.Namespace) -> int:
    check.number("--confidence", args.confidence, 0.0, 1.0, low_open=True, high_open=True)
    out = output_directory(args.out or _default_out(args.results), "--out", FILES)
    try:
        read = read_results(args.results, args.skip_bad_rows)
    except BadRow as error:
        raise ValueError(f"{error}; --skip-bad-rows leaves such rows out") from None
    if read.bad:
        print(f"skipped {len(read.bad)} bad row(s): " + "; ".join(read.bad), file=sys.stderr)
    if read.duplicates:
        differ = f", {read.differing} of them with other metrics" if read.differing else ""
        print(
            f"left out {read.duplicates} row(s) that repeat a run already read (same key"
            f"{differ}); each run counts once, by its first row",
            file=sys.stderr,
        )
    if read.failures:
        print(f"{len(read.failures)} run(s) failed: listed in summary.md", file=sys.stderr)
    runs = aggregate.runs_of(read.rows)
    if not runs:
        raise ValueError(f"RESULTS {' '.join(args.results)}: holds no runs")
    known = sorted({m for run in runs for m in run.metrics})
    unknown = [m for m in args.metrics if m not in known]
    if unknown:
        raise ValueError(f"--metrics: unknown metric(s) {unknown}; the results have {known}")
    table = aggregate.summarise(runs, args.metrics, args.seed, args.confidence)
    markdown = aggregate.summary_markdown(table, args.metrics, args.confidence)
    markdown += aggregate.failures_markdown(read.failures)
    write_text(out / "summary.md", markdown)
    write_text(out / "summary.csv", aggregate.summary_csv(table, args.metrics))
    write_text(out / "runs.csv", aggregate.runs_csv(runs))
    plots.save_png(plots.learning_curves(runs, args.seed, args.confidence), out / "curves.png")
    plots.save_png(plots.final_speeds(runs), out / "speeds.png")
    print(markdown)
    print(f"{len(runs)} runs in {len(table)} groups; tables and plots in {out}/")
    return 0
