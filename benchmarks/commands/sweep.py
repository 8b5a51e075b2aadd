"""Run a grid of learners x env variants x seeds, one results row per run.

The grid comes from flags, from a TOML file (--config), or both (flags win; --vary and
--learner-option add to the file's tables). A TOML file holds the same keys as the flags:

    algos = ["cooperative_q", "independent_q"]
    env = "Kafka"
    seed = 0
    n_seeds = 5
    episodes = 300
    [vary]
    p_fail = [0.0, 0.1]
    coupling = ["full", "sparse"]
    [learner_options.cooperative_q]
    gamma = 0.9

Each completed run is appended to the results file (JSON Lines) at once. Running the same sweep
again, after Ctrl-C, a killed process or a crash, runs only the runs the file does not hold yet:
no run is lost or duplicated. Runs are deterministic given their spec and seed, so the local pool
and a Ray cluster write the same results.

Runs that differ only in their seed, of a tabular Q-learner on an env variant without randomness
in its steps (p_fail 0, slip_std 0, terminate_on_fall false), learn batched over seeds
(agents.batched), at most 64 runs to a batch and at least one batch per worker: the same rows as
one run at a time (train_s is then the batch's learning time divided by its runs), in a fraction
of the learning time. --no-batch runs one run at a time.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import sys
from pathlib import Path
from typing import Any

from benchmarks.commands.common import (
    DOCS,
    add_budget,
    add_evaluation,
    add_field,
    count,
    given,
    pairs_to_dict,
    seed,
)
from benchmarks.sweep.executors import EXECUTORS, RunFailed, make_executor
from benchmarks.sweep.grid import RunSpec, expand, parse_value, read_toml, sweep_from
from benchmarks.sweep.plugins import make_env
from benchmarks.sweep.results import ResultsWriter, read_rows
from benchmarks.sweep.runner import build, plan, run_task

HELP = "run a grid of learners x env variants x seeds (resumable)"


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


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--config", metavar="TOML", help="a TOML file of sweep keys (see above)")
    add_field(parser, "algos", "--algo", nargs="+", metavar="ALGO")
    add_field(parser, "env", metavar="ID")
    parser.add_argument(
        "--vary",
        nargs="+",
        action="append",
        default=[],
        metavar=("OPTION", "VALUE"),
        help=DOCS["vary"] + " Each VALUE is JSON when it parses (0.1, 4, true, "
        '\'{"L2": "stuck"}\'), else a string (sparse). Repeat for several options.',
    )
    add_field(parser, "seed", type=seed, metavar="S")
    add_field(parser, "n_seeds", type=count, metavar="N")
    add_budget(parser)
    parser.add_argument(
        "--learner-option",
        nargs=3,
        action="append",
        default=[],
        metavar=("ALGO", "NAME", "VALUE"),
        help="a keyword argument of one learner's constructor (VALUE parsed as --vary's); repeat "
        "for several",
    )
    add_evaluation(parser)
    parser.add_argument(
        "--results", default="results.jsonl", metavar="FILE", help="the results file (JSONL)"
    )
    parser.add_argument("--executor", choices=EXECUTORS, default="local", help="where runs execute")
    parser.add_argument(
        "--workers",
        type=count,
        metavar="N",
        help="local: worker processes (default: one per CPU); ray: CPUs of the local Ray "
        "instance when no --address is given (default 2)",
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


def _flags(args: argparse.Namespace) -> dict[str, Any]:
    """The sweep keys given as flags."""
    flags = given(args, SWEEP_FLAGS)
    vary = {}
    for option, *values in args.vary:
        if not values:
            raise ValueError(f"--vary {option}: give at least one value")
        if option in vary:
            raise ValueError(f"--vary {option}: given twice")
        vary[option] = [parse_value(v) for v in values]
    if vary:
        flags["vary"] = vary
    learner_options: dict[str, list] = {}
    for algo, name, value in args.learner_option:
        learner_options.setdefault(algo, []).append((name, value))
    if learner_options:
        flags["learner_options"] = {
            algo: pairs_to_dict(pairs, f"--learner-option {algo}")
            for algo, pairs in learner_options.items()
        }
    return flags


def check(specs: list[RunSpec]) -> None:
    """Make every env variant and every learner once, so that a bad option fails now, naming
    itself, rather than in a worker."""
    variants = {json.dumps(s.env_options, sort_keys=True): s for s in specs}
    for spec in variants.values():
        make_env(spec.env, spec.env_options)
    for spec in {s.algo: s for s in specs}.values():
        try:
            build(spec)
        except TypeError as error:
            raise ValueError(f"learner {spec.algo!r}: {error}") from None


def run(args: argparse.Namespace) -> int:
    toml = read_toml(args.config) if args.config else None
    specs = expand(sweep_from(toml, _flags(args)))
    executor = make_executor(args.executor, args.workers, args.address)
    check(specs)
    results = Path(args.results)
    if args.dry_run:
        done = {row["key"] for row in read_rows(results)} if results.exists() else set()
        _tasks(_summary(specs, done, results), args, executor.workers)
        for spec in specs:
            print(f"{'done' if spec.key in done else 'todo'}  {spec.key}  {spec.name}")
        return 0
    from tqdm.auto import tqdm

    with ResultsWriter(results) as writer:
        todo = _summary(specs, writer.keys, results)
        tasks = _tasks(todo, args, executor.workers)
        bar = tqdm(total=len(specs), initial=len(specs) - len(todo), unit="run", desc="sweep")
        items = [[s.to_dict() for s in task] for task in tasks]
        outcomes = executor.map_unordered(run_task, items)
        try:
            with contextlib.closing(outcomes):
                for index, rows in outcomes:
                    if [row["key"] for row in rows] != [s.key for s in tasks[index]]:
                        raise RuntimeError(f"{_name(tasks[index])} returned other runs' rows")
                    for row in rows:
                        writer.append(row)
                        bar.update(1)
        except RunFailed as failure:
            raise RuntimeError(
                f"{_name(tasks[failure.index])} raised (the runs completed are saved; the same "
                f"command runs the rest):\n{failure.detail}"
            ) from None
        except KeyboardInterrupt:
            done = sum(s.key in writer.keys for s in specs)
            bar.close()
            print(
                f"interrupted: {done} of the {len(specs)} runs are in {results}; run the same "
                "command again to run the rest",
                file=sys.stderr,
            )
            return 130
        finally:
            bar.close()
    return 0


def _tasks(todo: list[RunSpec], args: argparse.Namespace, workers: int) -> list[list[RunSpec]]:
    """The tasks that run ``todo`` (batches unless --no-batch); print how many runs are batched."""
    tasks = [[s] for s in todo] if args.no_batch else plan(todo, workers)
    batches = [task for task in tasks if len(task) > 1]
    if batches:
        runs = sum(map(len, batches))
        print(f"{runs} of them batched over seeds, in {len(batches)} tasks", file=sys.stderr)
    return tasks


def _name(task: list[RunSpec]) -> str:
    """A task in messages: its run, or its batch's runs."""
    if len(task) == 1:
        return f"run {task[0].name}"
    return f"the batch of {len(task)} runs {task[0].name} ... {task[-1].name}"


def _summary(specs: list[RunSpec], done: set[str], results: Path) -> list[RunSpec]:
    """Print how many runs are done; return those to run."""
    todo = [s for s in specs if s.key not in done]
    print(
        f"{len(specs)} runs, {len(specs) - len(todo)} already in {results}, {len(todo)} to run",
        file=sys.stderr,
    )
    return todo
