"""Run a grid of learner settings x env variants x seeds, one results row per run.

The grid comes from flags, from a TOML file (--config), or both (flags win; --vary, --zipped and
--learner-option add to the file's tables). A TOML file holds the same keys as the flags of the
grid, and results (the results file; --results overrides it):

    results = "results.jsonl"
    algos = ["cooperative_q", "independent_q"]
    env = "Kafka"
    seed = 0
    n_seeds = 5
    episodes = 300
    [vary]                            # env variants: the product of the lists
    p_fail = [0.0, 0.1]
    [[zipped]]                        # env options that vary together (one more factor)
    n_pairs = [2, 3]
    init = ["BCBC", "BCBCBC"]
    [learner_options.cooperative_q]   # fixed options of one learner
    share = "roles"
    [grid.cooperative_q]              # swept options of one learner: a run per value
    gamma = [0.3, 0.9]

That is 2 x 2 env variants, 2 + 1 learner settings and 5 seeds: 60 runs. A learner option the
learner does not take is an error naming the learner, the option, the options it takes and the
closest, before any run starts; so is every other bad value.

A learner or env named 'module:Class' or 'module:id' (by a flag or in the TOML file) imports that
module, which runs its code: a sweep file is a program, like a Python script; run only those you
trust. A results file is data: nothing it holds is ever imported.

Each completed run is appended to the results file (JSON Lines) at once. Running the same sweep
again, after Ctrl-C, a killed process or a crash, runs only the runs the file does not hold yet:
no run is lost or duplicated. A run that raises (a variant whose physics diverges) is recorded as
failed, with its error, and the sweep goes on with the others, then exits with status 1 naming
the failures; a re-run skips the runs recorded as failed (runs are deterministic: they would fail
again) unless --retry-failed, and the report lists them.

Every row read is checked (its key is the hash of its spec, of this spec version): a bad line
(blank, garbled, a field missing or of the wrong type, an edited spec) stops the sweep, naming
it; with --skip-bad-rows it is left in the file, not counted as done, and its run runs again.
Runs are deterministic given their spec and seed, so the local pool and a Ray cluster write the
same results. The runs are made as they are needed, never all at once (a sweep of millions of
seeds starts at once), and before any run each value of every option is checked once (not every
combination of them).

Runs that differ only in their seed, of a tabular Q-learner on an env variant without randomness
in its steps (p_fail 0, slip_std 0, terminate_on_fall false), learn batched over seeds
(agents.batched), at most 64 runs to a batch and at least one batch per worker: the same rows as
one run at a time (train_s is then the batch's learning time divided by its runs), in a fraction
of the learning time. --no-batch runs one run at a time.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from benchmarks.commands.common import (
    DOCS,
    add_budget,
    add_evaluation,
    add_field,
    add_learner_options,
    count,
    given,
    learner_option_tables,
    learners_help,
    option_values,
    output_file,
    seed,
    share_note,
)
from benchmarks.sweep.executors import EXECUTORS, RunFailed, make_executor
from benchmarks.sweep.grid import Runs, RunSpec, expand, read_toml, sweep_from
from benchmarks.sweep.plugins import make_env, make_learner
from benchmarks.sweep.results import BadRow, ResultsWriter, held_specs, is_failure
from benchmarks.sweep.runner import plan_stream, run_seeds, run_task_or_fail, task_cost

DEFAULT_RESULTS = "results.jsonl"
HELP = "run a grid of learner settings x env variants x seeds (resumable)"


SWEEP_FLAGS = (
    "algos",
    "env",
    "seed",
    "n_seeds",
    "episodes",
    "steps",
    "generations",
    "eval_steps",
    "eval_rollouts",
    "curve_points",
)


def epilog() -> str:
    """Return the end of ``--help``: the learners and their budgets, and sharing."""
    return learners_help("give one or more: each learner gets the one it takes")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--config", metavar="TOML", help="a TOML file of sweep keys (see above)")
    add_field(parser, "algos", "--algo", nargs="+", metavar="ALGO")
    add_field(parser, "env", metavar="ID")
    values = ' Each VALUE is JSON when it parses (0.1, 4, true, \'{"L2": "stuck"}\'), else a string'
    tails = {
        "vary": f"{values} (sparse). Repeat for several options.",
        "zipped": f" The options of every --zipped form one table.{values}.",
    }
    for name, tail in tails.items():
        parser.add_argument(
            f"--{name}",
            nargs="+",
            action="append",
            default=[],
            metavar=("OPTION", "VALUE"),
            help=DOCS[name] + tail,
        )
    add_field(parser, "seed", type=seed, metavar="S")
    add_field(parser, "n_seeds", type=count, metavar="N")
    add_budget(parser)
    add_learner_options(parser, several=True)
    add_evaluation(parser)
    parser.add_argument(
        "--results",
        metavar="FILE",
        help=f"the results file (JSONL; default: the TOML file's results, else {DEFAULT_RESULTS})",
    )
    parser.add_argument(
        "--retry-failed",
        action="store_true",
        help="run again the runs the results file records as failed (by default they are skipped)",
    )
    parser.add_argument(
        "--skip-bad-rows",
        action="store_true",
        help="go on past bad lines of the results file (they stay in it; their runs run again)",
    )
    parser.add_argument("--executor", choices=EXECUTORS, default="local", help="where runs execute")
    parser.add_argument(
        "--workers",
        type=count,
        metavar="N",
        help="local: worker processes (default: one per CPU); ray: the runs at once that "
        "batches are split for (default: the cluster's CPUs with --address, else 2: the CPUs "
        "of the local Ray instance started)",
    )
    parser.add_argument(
        "--address",
        metavar="ADDR",
        help="ray: the cluster to connect to ('auto', 'ray://host:10001' or host:port); "
        "default: start a local Ray instance",
    )
    parser.add_argument(
        "--no-batch",
        action="store_true",
        help="run every run on its own, even where the learner learns batched over seeds (same "
        "rows, slower; for timing single runs)",
    )
    parser.add_argument(
        "--dry-run", action="store_true", help="list the runs and which are done; run nothing"
    )


def flags_of(args: argparse.Namespace) -> dict[str, Any]:
    """Return the sweep keys given as flags."""
    flags = given(args, SWEEP_FLAGS)
    vary = option_values(args.vary, "--vary")
    if vary:
        flags["vary"] = vary
    zipped = option_values(args.zipped, "--zipped")
    if zipped:
        flags["zipped"] = [zipped]
    fixed, swept = learner_option_tables(args.learner_option)
    if fixed:
        flags["learner_options"] = fixed
    if swept:
        flags["grid"] = swept
    return flags


def check_options(runs: Runs) -> None:
    """Make the first env variant, each other value of every varied option once (on the first
    variant's other values: as many envs as values, not the product of them), and every learner
    setting once on the first variant, so that a bad option fails now, naming itself, rather than
    in a worker; print a note for a learner left to keep a table per leg
    (:func:`~benchmarks.commands.common.share_note`). A combination of good values that a variant
    refuses fails its runs, which the sweep records as failed."""
    first, *others = runs.variants.one_change_each()
    env = make_env(runs.env, first)
    for options in others:
        make_env(runs.env, options)
    learner_seed, _ = run_seeds(runs.sweep.seed)
    noted = set()
    for algo, options in runs.learner_settings():
        make_learner(algo, env, learner_seed, options)
        flag = "share" if len(runs.settings) == 1 else f"{algo}.share"
        note = share_note(algo, options, env, flag)
        if note and algo not in noted:
            noted.add(algo)
            print(f"hexapod sweep: {note}", file=sys.stderr)


def _report_skipped(path: Path, bad: list[str]) -> None:
    if bad:
        print(
            f"skipped {len(bad)} bad row(s), not counted as done (their runs run again; the "
            f"lines stay in {path}): " + "; ".join(bad),
            file=sys.stderr,
        )


def _held(runs: Runs, specs: dict[str, RunSpec]) -> int:
    """How many of the runs the rows ``specs`` (key -> spec) hold."""
    return sum(1 for spec in specs.values() if spec in runs)


def _summary(runs: Runs, done: int, failed: int, retry: bool, results: Path) -> None:
    skipped = 0 if retry else failed
    before = ""
    if failed:
        what = "--retry-failed: they run again" if retry else "skipped; --retry-failed runs them"
        before = f", {failed} failed before ({what})"
    print(
        f"{len(runs)} runs, {done} already in {results}{before}, "
        f"{len(runs) - done - skipped} to run",
        file=sys.stderr,
    )


def results_path(args: argparse.Namespace, toml: dict[str, Any] | None) -> tuple[Path, dict]:
    """Return the results file (``--results``, else the TOML file's ``results``, else results.jsonl)
    and the TOML table without it."""
    toml = dict(toml or {})
    path = toml.pop("results", None)
    if path is not None and not isinstance(path, str):
        raise ValueError(f"{args.config}: results: expected a file name, got {path!r}")
    return output_file(args.results or path or DEFAULT_RESULTS, "--results"), toml


def run(args: argparse.Namespace) -> int:
    toml = read_toml(args.config) if args.config else None
    results, toml = results_path(args, toml)
    runs = expand(sweep_from(toml, flags_of(args)))
    executor = make_executor(args.executor, args.workers, args.address)
    check_options(runs)
    try:
        if args.dry_run:
            return _dry_run(runs, results, args.skip_bad_rows, args.retry_failed)
        with ResultsWriter(results, args.skip_bad_rows) as writer:
            return _sweep(runs, writer, executor, args.no_batch, args.retry_failed)
    except BadRow as error:
        raise ValueError(f"{error}; --skip-bad-rows goes on without such rows") from None


def _dry_run(runs: Runs, results: Path, skip_bad: bool, retry: bool) -> int:
    bad: list[str] = []
    failed: dict[str, RunSpec] = {}
    specs = held_specs(results, skip_bad, bad, failed=failed) if results.exists() else {}
    _report_skipped(results, bad)
    _summary(runs, _held(runs, specs), _held(runs, failed), retry, results)
    for spec in runs:
        status = "done" if spec.key in specs else "failed" if spec.key in failed else "todo"
        print(f"{status}  {spec.key}  {spec.name}")
    return 0


def _sweep(runs: Runs, writer: ResultsWriter, executor, no_batch: bool, retry: bool) -> int:
    results = writer.path
    _report_skipped(results, writer.bad)
    done = _held(runs, writer.specs)
    failed_before = _held(runs, writer.failed)
    _summary(runs, done, failed_before, retry, results)
    todo = (
        spec
        for spec in runs
        if spec.key not in writer.keys and (retry or spec.key not in writer.failed)
    )
    tasks = ([spec] for spec in todo) if no_batch else plan_stream(todo, executor.workers)
    in_flight: dict[int, tuple[list[RunSpec], int]] = {}
    batches: list[int] = []
    skipped = 0 if retry else failed_before
    bar = CostBar(len(runs) - done - skipped)

    def items() -> Iterator[list[dict]]:
        for index, task in enumerate(tasks):
            in_flight[index] = task, bar.planned(task)
            if len(task) > 1:
                batches.append(len(task))
            yield [spec.to_dict() for spec in task]

    ran = 0
    failures: list[dict] = []
    outcomes = executor.map_unordered(run_task_or_fail, items())
    try:
        for index, rows in outcomes:
            task, weight = in_flight.pop(index)
            if [row["key"] for row in rows] != [spec.key for spec in task]:
                raise RuntimeError(f"{_name(task)} returned other runs' rows")
            for row in rows:
                written = writer.append(row)
                if is_failure(row):
                    failures.append(row)
                else:
                    ran += written
            bar.done(weight, len(rows))
    except RunFailed as failure:  # the executor itself failed (a worker died)
        raise RuntimeError(
            f"{_name(in_flight[failure.index][0])} raised (the runs completed are saved; the same "
            f"command runs the rest):\n{failure.detail}"
        ) from None
    except KeyboardInterrupt:
        bar.close()
        print(
            f"interrupted: {_held(runs, writer.specs)} of the {len(runs)} runs are in {results}; "
            "run the same command again to run the rest",
            file=sys.stderr,
        )
        return 130
    finally:
        outcomes.close()
        bar.close()
    if batches:
        print(
            f"{sum(batches)} of the {ran + len(failures)} runs batched over seeds, in "
            f"{len(batches)} " + ("task" if len(batches) == 1 else "tasks"),
            file=sys.stderr,
        )
    print(
        f"{len(runs)} runs of this sweep in {results} ({ran} new); next: hexapod report {results}"
    )
    failed = _held(runs, writer.failed)
    if failed:
        raise RuntimeError(_failures_message(failures, failed, results))
    return 0


class CostBar:
    """The sweep's progress bar over the runs to do, weighted by their estimated cost
    (:func:`~benchmarks.sweep.runner.task_cost`: a run learned in a batch costs a fraction of
    one learned alone), as the reproduction's bar is: its time left is the work left at the rate
    measured so far. Tasks are weighed as they are planned; the runs not planned yet count at the
    mean cost of those planned."""

    def __init__(self, runs: int) -> None:
        from tqdm.auto import tqdm

        self.runs, self.planned_runs, self.planned_weight, self.done_runs = runs, 0, 0, 0
        self.bar = tqdm(
            total=max(runs, 1),
            initial=0 if runs else 1,  # nothing to do: done
            desc="sweep",
            bar_format="{desc}: {percentage:3.0f}%|{bar}| [{elapsed}<{remaining}]{postfix}",
        )

    def planned(self, task: list[RunSpec]) -> int:
        """Weigh a task as it is planned; its weight (milliseconds of estimated CPU)."""
        weight = max(1, round(1000 * task_cost(task)))
        self.planned_runs += len(task)
        self.planned_weight += weight
        unplanned = max(0, self.runs - self.planned_runs)
        self.bar.total = self.planned_weight + round(
            unplanned * self.planned_weight / self.planned_runs
        )
        return weight

    def done(self, weight: int, runs: int) -> None:
        """Advance by a task's weight, its ``runs`` runs done."""
        self.done_runs += runs
        self.bar.set_postfix_str(f"{self.done_runs}/{self.runs} runs", refresh=False)
        self.bar.update(weight)

    def close(self) -> None:
        self.bar.close()


def _failures_message(failures: list[dict], failed: int, results: Path) -> str:
    """What the sweep says when runs of it are recorded as failed: how many, the first error."""
    first = (
        f"; the first: run {RunSpec.from_dict(failures[0]['spec']).name}: {failures[0]['failed']}"
        if failures
        else ""
    )
    return (
        f"{failed} run(s) of this sweep are recorded as failed in {results} ({len(failures)} "
        f"now{first}); the others are done; a re-run skips the failed runs, --retry-failed runs "
        "them again; hexapod report lists them"
    )


def _name(task: list[RunSpec]) -> str:
    """A task in messages: its run, or its batch's runs."""
    if len(task) == 1:
        return f"run {task[0].name}"
    return f"the batch of {len(task)} runs {task[0].name} ... {task[-1].name}"
