"""The paper's Kafka experiment for every learner that learns per step, over many seeds.

Each of the package's learners (:data:`agents.registry.BUILT_IN`, and those the user adds) whose
``learn`` takes a budget of steps (the tabular Q-learners and the DQN baselines; not the GA, which
scores whole controllers) gets the
experiment of Figure 5: the Kafka robot, 10-step episodes from BCBCBC, the paper's linear
``p_explore`` from 1 to 0 over the run, 3000 steps. Each run is a sweep run, scored exactly
(:mod:`benchmarks.reproduce.training`): ``return_ratio`` (the greedy controller's 10-step return
from BCBCBC over the DP optimum, 60 clicks) and ``speed`` (its clicks per step over a long run).
Random lookup tables, one per seed, give the floor. The same machinery runs the experiment on
noisy and damaged variants (:mod:`benchmarks.reproduce.damage`).
"""

from __future__ import annotations

import json
import shlex
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from agents.registry import BUILT_IN, LEARNERS
from benchmarks.files import write_csv, write_text
from benchmarks.reproduce import scoring
from benchmarks.reproduce.jobs import Job
from benchmarks.reproduce.kafka import LEARNER_OPTIONS, STEPS, random_controller
from benchmarks.reproduce.markdown import table
from benchmarks.reproduce.training import kafka_spec
from benchmarks.sweep import plots, runner
from benchmarks.sweep.aggregate import mean_interval, runs_of
from benchmarks.sweep.grid import RunSpec
from benchmarks.sweep.plugins import budget_keywords, make_env, resolve_learner, resolved_options
from benchmarks.sweep.results import make_row

FILES = {
    "table_md": "baselines.md",
    "table_csv": "baselines.csv",
    "runs_csv": "baselines_runs.csv",
    "curves": "baselines_curves.png",
    "scores": "baselines_scores.png",
}
DQN_OPTIONS = {
    "n_envs": 2,
    "train_freq": 1,
    "gradient_steps": 1,
    "batch_size": 256,
    "learning_rate": 3e-3,
    "exploration_fraction": 1.0,
    "exploration_final_eps": 0.0,
}
"""The DQN baselines' settings here: the paper's linear p_explore from 1 to 0 over the run (each
leg, or robot for the central DQN, exploring on its own draw: agents.dqn's default), and one
gradient step of 256 transitions per step of 2 robots (1500 steps in a run of 3000 robot steps)
at a learning rate of 3e-3; the others are agents.dqn's defaults. The README says why."""
RANDOM = "random tables"
OPTIMUM = "DP optimum"
IDS = {OPTIMUM: "dp_optimum", RANDOM: "random_tables"}
"""The keys in results.json of the rows that are no learner (a learner's is its registry name)."""
METRIC_COLUMNS = {
    "return_ratio": ("greedy 10-step return / optimum", 3),
    "speed": ("long-run speed (clicks/step)", 2),
    "fall_rate": ("falls per step", 3),
    "standstill": ("long run standing still", 2),
}
"""The metrics summarised over seeds, in the tables' order: each column's header and digits."""
METRICS = tuple(METRIC_COLUMNS)
METRIC_HEADERS = [header for header, _ in METRIC_COLUMNS.values()]
CONFIDENCE = 0.95
SEPARATE_CHUNK = 5
"""Tabular runs that cannot learn batched over seeds go to the pool this many at a time."""
SHORTEST_JOB = 4.0
"""The DQN and GA runs go to the pool in jobs of this many estimated seconds or more, so that short
runs share a worker's start-up (torch and Stable-Baselines3 for the DQNs)."""


DEEP_BUILT_INS = ("shared_ppo", "central_ppo")
"""Built-in deep learners that are not the paper's baselines (``hexapod train`` takes them)."""


def learners(extra: Sequence[str] = ()) -> list[str]:
    """Return the package's own learners that learn per step (the tabular ones and the DQN
    baselines, these known without importing torch, which this process does not need; not the deep
    built-ins of :data:`DEEP_BUILT_INS`), then the learners ``extra`` the user names: the paper's
    table never depends on the plug-ins installed.

    Raises:
        ValueError: a name of ``extra`` is not a learner, cannot be loaded, is given twice or is
            already run, or its ``learn`` takes no budget of steps.
    """
    names = [
        n
        for n in BUILT_IN
        if is_dqn(n) or (n not in DEEP_BUILT_INS and "steps" in budget_keywords(LEARNERS[n]))
    ]
    for name in extra:
        if name in names:
            raise ValueError(f"--algo {name}: named twice, or one of the package's {names}")
        if "steps" not in budget_keywords(resolve_learner(name)):
            raise ValueError(
                f"--algo {name}: its learn() takes no budget of steps (the baselines give "
                "every learner a budget of steps)"
            )
        names.append(name)
    return names


def is_dqn(name: str) -> bool:
    """Whether ``name`` (a registered name or a ``"module:Class"``) is a DQN baseline (known
    without importing torch)."""
    entry = LEARNERS.entry(name) or name
    return (entry.partition(":")[0] if isinstance(entry, str) else entry.__module__) == "agents.dqn"


def specs(
    budget,
    seed: int,
    seeds: int,
    env_options: dict | None = None,
    extra: Sequence[str] = (),
) -> list[RunSpec]:
    """Return every run: ``seeds`` seeds from ``seed`` per learner of :func:`learners` (``extra``
    the user's besides the package's; at most the budget's ``dqn_seeds`` for the DQNs, of
    ``dqn_steps``; ``steps`` for the others; long runs of ``long_run_steps``), on the Kafka variant
    ``env_options``."""
    runs = []
    for name in learners(extra):
        dqn = is_dqn(name)
        options = DQN_OPTIONS if dqn else LEARNER_OPTIONS
        n = min(seeds, budget.dqn_seeds) if dqn else seeds
        steps = budget.dqn_steps if dqn else budget.steps
        runs += [
            kafka_spec(name, options, s, steps, budget.long_run_steps, env_options)
            for s in range(seed, seed + n)
        ]
    return runs


def sweep_commands(specs: Sequence[RunSpec]) -> list[str]:
    """Return the ``hexapod sweep`` commands whose runs are ``specs`` (the same keys: the same runs,
    seed for seed), one per group of learners that share a budget, seeds, variant and evaluation. A
    sweep's metrics are sampled rollouts where the reproduction's are exact expectations: the same
    on deterministic variants (Kafka), within sampling noise on noisy ones.

    Raises:
        ValueError: a learner's seeds are not consecutive (no sweep runs them).
    """
    seeds: dict[tuple[str, str], list[int]] = {}
    settings: dict[tuple[str, str], RunSpec] = {}
    for spec in specs:
        setting = (spec.algo, runner.seedless(spec))
        seeds.setdefault(setting, []).append(spec.seed)
        settings.setdefault(setting, spec)
    groups: dict[str, list[RunSpec]] = {}
    for setting, spec in settings.items():
        first, n = min(seeds[setting]), len(seeds[setting])
        if sorted(seeds[setting]) != list(range(first, first + n)):
            raise ValueError(f"specs: the seeds of {spec.algo} are not consecutive")
        shared = {**spec.to_dict(), "algo": None, "learner_options": None, "seed": (first, n)}
        groups.setdefault(json.dumps(shared, sort_keys=True), []).append(spec)
    return [_sweep_command(group, *json.loads(key)["seed"]) for key, group in groups.items()]


def _sweep_command(group: Sequence[RunSpec], seed: int, n_seeds: int) -> str:
    """The sweep of the learners of ``group`` (a spec each: all but algo and learner options
    alike) over ``n_seeds`` seeds from ``seed``; each learner's options that differ from its
    defaults given as ``--learner-option ALGO.NAME VALUE``."""
    first = group[0]
    env = first.env.removeprefix("hexapod_envs/").removesuffix("-v0")
    words = ["hexapod", "sweep", "--algo", *(spec.algo for spec in group), "--env", env]
    for option, value in first.env_options.items():
        words += ["--vary", option, json.dumps(value)]
    for unit, total in first.budget.items():
        words += [f"--{unit}", str(total)]
    words += ["--seed", str(seed), "--n-seeds", str(n_seeds)]
    words += ["--eval-steps", str(first.eval_steps), "--eval-rollouts", str(first.eval_rollouts)]
    words += ["--curve-points", str(first.curve_points)]
    given = {spec.algo: _non_default(spec) for spec in group}
    common = {
        k: v for k, v in given[first.algo].items() if all(o.get(k) == v for o in given.values())
    }
    for option, text in common.items():
        words += ["--learner-option", option, text]
    for algo, options in given.items():
        for option, text in options.items():
            if option not in common:
                words += ["--learner-option", f"{algo}.{option}", text]
    return shlex.join(words)


def _non_default(spec: RunSpec) -> dict[str, str]:
    """The spec's learner options that differ from the learner's defaults, as command-line
    values (JSON, a string bare)."""
    defaults = resolved_options(resolve_learner(spec.algo), {})
    return {
        option: value if isinstance(value, str) else json.dumps(value)
        for option, value in spec.learner_options.items()
        if option not in defaults or json.dumps(defaults[option]) != json.dumps(value)
    }


def commands_markdown(rows: Sequence[dict]) -> str:
    """Return the :func:`sweep_commands` of the runs of ``rows`` (results rows), as Markdown."""
    commands = sweep_commands([RunSpec.from_dict(row["spec"]) for row in rows])
    return (
        "The same runs, seed for seed, with `hexapod sweep` (whose metrics are sampled rollouts "
        "where these are exact: equal on Kafka, within sampling noise on noisy variants; "
        "`hexapod report` summarises its results file):\n\n```\n" + "\n".join(commands) + "\n```\n"
    )


def cost(spec: RunSpec, batch: int | None = None) -> float:
    """Estimated CPU seconds of a run (its share of a batch of ``batch`` runs learned together;
    None: a run of its own), as measured on this package's machine: the progress bar weighs the
    jobs by it."""
    if is_dqn(spec.algo):
        options = {**DQN_OPTIONS, **spec.learner_options}
        batch_steps = spec.budget["steps"] / options["n_envs"]
        updates = batch_steps / options["train_freq"] * options["gradient_steps"]
        return 0.5 + 0.0003 * spec.budget["steps"] + 0.0022 * updates
    return runner.run_cost(spec, batch)


def jobs(runs: Sequence[RunSpec]) -> list[Job]:
    """Return the jobs that train and score ``runs``: the seeds of a tabular learner on a variant in
    one job (learned in one batch where :mod:`agents.batched` supports the variant, else in chunks
    of separate runs); the other runs (the DQNs, the GA) in jobs of at least :data:`SHORTEST_JOB`
    estimated seconds."""
    groups: dict[str, list[RunSpec]] = {}
    for spec in runs:
        groups.setdefault(runner.seedless(spec), []).append(spec)
    chunks: list[tuple[list[RunSpec], float]] = []
    singles: list[RunSpec] = []
    for group in groups.values():
        first = group[0]
        if is_dqn(first.algo) or "generations" in first.budget:
            singles += group
        elif runner.can_batch(first):
            chunks.append((group, sum(cost(spec, len(group)) for spec in group)))
        else:
            chunks += [
                (group[i : i + SEPARATE_CHUNK], sum(map(cost, group[i : i + SEPARATE_CHUNK])))
                for i in range(0, len(group), SEPARATE_CHUNK)
            ]
    packed: list[RunSpec] = []
    for spec in singles:
        packed.append(spec)
        if sum(map(cost, packed)) >= SHORTEST_JOB or spec is singles[-1]:
            chunks.append((packed, sum(map(cost, packed))))
            packed = []
    return [
        Job(
            label(chunk),
            "benchmarks.reproduce.training:train_and_score",
            ([spec.to_dict() for spec in chunk],),
            estimate,
        )
        for chunk, estimate in chunks
    ]


def label(chunk: Sequence[RunSpec]) -> str:
    """Return ``"hysteretic Q, seed 0-19"`` (every learner of a mixed chunk with its variant and
    seeds)."""
    names: dict[str, list[int]] = {}
    for spec in chunk:
        name = plots.learner_name(spec.algo)
        if spec.env_options:
            name += f" ({plots.variant_name(spec.env, spec.env_options)})"
        names.setdefault(name, []).append(spec.seed)
    return "; ".join(
        f"{name}, seed {seeds[0]}" + (f"-{seeds[-1]}" if len(seeds) > 1 else "")
        for name, seeds in names.items()
    )


def random_specs(
    seed: int, seeds: int, long_run_steps: int, env_options: dict | None = None
) -> list[RunSpec]:
    """Return the runs of random lookup tables, one per seed from ``seed``: the paper's run with
    :data:`RANDOM` for the learner (the seed draws the tables: :func:`random_controller`)."""
    return [
        kafka_spec(RANDOM, LEARNER_OPTIONS, s, STEPS, long_run_steps, env_options, learner=False)
        for s in range(seed, seed + seeds)
    ]


def random_rows(
    seed: int, seeds: int, long_run_steps: int, env_options: dict | None = None
) -> list[dict[str, Any]]:
    """Rows for uniformly random lookup tables (one per leg role), one per seed
    (:func:`random_specs`)."""
    runs = random_specs(seed, seeds, long_run_steps, env_options)
    env = make_env(runs[0].env, runs[0].env_options)
    controllers = [random_controller(run.seed, env) for run in runs]
    metrics = scoring.score(env.model, controllers, int(env.max_cycles), long_run_steps)
    empty = runner.episode_curve(None, [], 0)
    return [
        make_row(run.key, run.to_dict(), m, empty, {}) for run, m in zip(runs, metrics, strict=True)
    ]


@dataclass(frozen=True)
class Row:
    """One line of a comparison table."""

    learner: str
    seeds: int
    steps: int | None
    summary: dict[str, tuple[float, float, float]]  # metric -> (mean, low, high)
    optimal: int | None  # seeds whose greedy return is the optimum


def summarise(rows: Sequence[dict], random: Sequence[dict], seed: int) -> list[Row]:
    """Return the DP optimum, random tables, then each learner in the order of ``rows``: the mean
    and bootstrap interval over seeds of each metric."""
    rng = np.random.default_rng(seed)
    first = rows[0]["metrics"]
    optimum = {
        "return_ratio": 1.0,
        "speed": first["optimal_gain"],
        "fall_rate": 0.0,
        "standstill": 0.0,
    }
    table_rows = [Row(OPTIMUM, 0, None, {m: (v, v, v) for m, v in optimum.items()}, None)]
    groups: dict[str, tuple[int | None, list[dict]]] = {}
    if random:
        groups[RANDOM] = (None, list(random))
    for row in rows:
        spec = row["spec"]
        budget = spec["budget"].get("steps", spec["budget"].get("generations"))
        groups.setdefault(spec["algo"], (budget, []))[1].append(row)
    for name, (steps, members) in groups.items():
        summary = {}
        for metric in METRICS:
            values = np.array([m["metrics"][metric] for m in members], dtype=np.float64)
            mean, low, high = mean_interval(values, rng, CONFIDENCE)
            summary[metric] = (float(mean), float(low), float(high))
        reached = sum(m["metrics"]["return_ratio"] > 1 - 1e-9 for m in members)
        table_rows.append(Row(name, len(members), steps, summary, reached))
    return table_rows


def cell(value: tuple[float, float, float], digits: int) -> str:
    mean, low, high = value
    if low == high:
        return f"{mean:.{digits}f}"
    return f"{mean:.{digits}f} [{low:.{digits}f}, {high:.{digits}f}]"


def metric_cells(row: Row) -> list[str]:
    """Return the row's :data:`METRICS` as the cells under :data:`METRIC_HEADERS`."""
    return [cell(row.summary[metric], digits) for metric, (_, digits) in METRIC_COLUMNS.items()]


def markdown(rows: Sequence[Row], budget_name: str = "training steps") -> str:
    ratio, *others = METRIC_HEADERS
    header = ["learner", "seeds", budget_name, ratio, "seeds at the optimum", *others]
    cells = []
    for row in rows:
        ratio, *others = metric_cells(row)
        optimal = "-" if row.optimal is None else f"{row.optimal}/{row.seeds}"
        steps = "-" if row.steps is None else row.steps
        cells.append([row.learner, row.seeds or "-", steps, ratio, optimal, *others])
    return table(header, cells, align="lrrlrlll")


def table_csv(rows: Sequence[Row]) -> tuple[list[str], list[list]]:
    header = ["learner", "seeds", "steps", "optimal_seeds"]
    header += [f"{m}_{part}" for m in METRICS for part in ("mean", "low", "high")]
    body = [
        [r.learner, r.seeds, r.steps or "", "" if r.optimal is None else r.optimal]
        + [x for m in METRICS for x in r.summary[m]]
        for r in rows
    ]
    return header, body


RUN_COLUMNS = ("greedy_return", "return_ratio", "speed", "reward_rate", "fall_rate", "standstill")


def runs_table(rows: Sequence[dict]) -> tuple[list[str], list[list]]:
    """Return every run on a line: learner, variant options, seed, budget and metrics."""
    return (
        ["learner", "env_options", "seed", "budget", *RUN_COLUMNS],
        [
            [
                row["spec"]["algo"],
                plots.variant_name(row["spec"]["env"], row["spec"]["env_options"]),
                row["spec"]["seed"],
                next(iter(row["spec"]["budget"].values())),
                *(row["metrics"][c] for c in RUN_COLUMNS),
            ]
            for row in rows
        ],
    )


def figures(rows: Sequence[dict], random: Sequence[dict], seed: int):
    """Plot the learning curves (episode return, DP optimum) and the scores of every learner."""
    runs = runs_of(rows)
    return (
        plots.learning_curves(runs, seed),
        plots.final_speeds(runs_of([*random, *rows]), ("return_ratio", "speed")),
    )


def write(rows: Sequence[dict], random: Sequence[dict], seed: int, out: Path) -> dict[str, Any]:
    """Write the tables and figures; returns the summary rows and file names."""
    summary = summarise(rows, random, seed)
    note = (
        f"Mean over seeds [{100 * CONFIDENCE:g}% bootstrap interval of the mean]; Kafka, "
        "10-step episodes from BCBCBC, linear p_explore from 1 to 0 over the training steps.\n\n"
    )
    commands = commands_markdown(rows)
    write_text(out / FILES["table_md"], note + markdown(summary) + "\n" + commands)
    write_csv(out / FILES["table_csv"], *table_csv(summary))
    write_csv(out / FILES["runs_csv"], *runs_table(rows))
    curves, scores = figures(rows, random, seed)
    plots.save_png(curves, out / FILES["curves"])
    plots.save_png(scores, out / FILES["scores"])
    return {"rows": summary, "commands": commands, "files": list(FILES.values())}


def headline(rows: Sequence[Row]) -> dict:
    """Return the rows for results.json, by learner (:data:`IDS` for the optimum and random
    tables)."""
    return {
        IDS.get(row.learner, row.learner): {
            "seeds": row.seeds,
            "steps": row.steps,
            "optimal_seeds": row.optimal,
            **{
                metric: dict(zip(("mean", "low", "high"), row.summary[metric], strict=True))
                for metric in METRICS
            },
        }
        for row in rows
    }
