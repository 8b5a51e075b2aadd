"""Sweep runs of the reproduction, scored exactly.

A run is a sweep :class:`~benchmarks.sweep.grid.RunSpec` (learner, env variant, effort, seed) and
learns as ``hexapod sweep`` learns it: runs that differ only in their seed learn in one batch where
:mod:`agents.batched` supports the learner and variant, separately otherwise
(:mod:`benchmarks.sweep.runner`). Its row is a sweep row whose metrics are the exact scores of
:mod:`benchmarks.reproduce.scoring` (the expectations of what the sweep's rollouts sample), over
episodes of the env's length and long runs of the spec's ``eval_steps``.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from benchmarks.reproduce import scoring
from benchmarks.sweep import plugins, runner
from benchmarks.sweep.grid import RunSpec
from benchmarks.sweep.results import make_row


def kafka_spec(
    algo: str,
    options: dict,
    seed: int,
    steps: int | None,
    long_run_steps: int,
    env_options: dict | None = None,
    generations: int | None = None,
    learner: bool = True,
) -> RunSpec:
    """Return the sweep run of ``algo`` in the paper's Kafka experiment (on the variant
    ``env_options``): ``steps`` training steps, or ``generations`` for the GA. The options of a
    ``learner`` are its resolved hyperparameters, as a sweep's run holds them
    (:func:`~benchmarks.sweep.plugins.resolved_options`); ``learner=False`` (random tables, no
    learner) keeps them as given."""
    budget = {"steps": steps} if generations is None else {"generations": generations}
    return RunSpec(
        algo=algo,
        env=plugins.env_id("Kafka"),
        env_options=dict(sorted((env_options or {}).items())),
        learner_options=(
            plugins.resolved_options(plugins.resolve_learner(algo), options)
            if learner
            else dict(sorted(options.items()))
        ),
        budget=budget,
        seed=seed,
        eval_steps=long_run_steps,
        eval_rollouts=1,
        curve_points=50,
    )


def train_and_score(specs: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """Return the rows of runs (spec dicts), in order; without timing, so that a row is a function
    of its spec. Runs that differ only in their seed learn together where they can."""
    runs = [RunSpec.from_dict(spec) for spec in specs]
    groups: dict[str, list[int]] = {}
    for i, run in enumerate(runs):
        groups.setdefault(runner.seedless(run), []).append(i)
    rows: list[dict[str, Any]] = [{}] * len(runs)
    for members in groups.values():
        for i, row in zip(members, _group_rows([runs[i] for i in members]), strict=True):
            rows[i] = row
    return rows


def _group_rows(runs: list[RunSpec]) -> list[dict[str, Any]]:
    """The rows of runs that differ only in their seed."""
    if runner.can_batch(runs[0]):  # a batch of one too: learn_seeds' path is the faster one
        trained, _ = runner.train_batch(runs)
    else:
        trained = [runner.train(run)[:2] for run in runs]
    first = runs[0]
    env = plugins.make_env(first.env, first.env_options)
    metrics = scoring.score(
        plugins.hexapod_model_or_none(env),
        [plugins.greedy_controller(first.algo, learner, env) for learner, _ in trained],
        horizon=int(env.max_cycles),
        steps=first.eval_steps,
    )
    return [
        make_row(run.key, run.to_dict(), values, curve, {})
        for run, (_, curve), values in zip(runs, trained, metrics, strict=True)
    ]
