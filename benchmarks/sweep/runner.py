"""One run: build the env variant and the learner, learn, evaluate the greedy controller.

Everything random in a run flows from its spec's seed: the learner's seed and the evaluation's
reset seeds are drawn from ``numpy.random.SeedSequence(seed)``, so a run gives the same row in any
process, under any executor. The metrics (all in treadmill clicks):

- ``greedy_return``: the greedy controller's mean return over ``eval_rollouts`` episodes of the
  env's own length (the fall penalty included), and ``optimal_return``, the best expected return
  of that many steps by dynamic programming, with ``return_ratio`` their ratio;
- ``speed``: its average distance per step over ``eval_rollouts`` rollouts of ``eval_steps`` steps,
  ``reward_rate`` the same with fall penalties, ``fall_rate`` the falls per step;
- ``optimal_gain``: the DP optimum of the average reward per step, and ``speed_ratio`` =
  ``reward_rate / optimal_gain`` (the speed as a fraction of the physical limit; for a controller
  that never falls, ``speed / optimal_gain``).

The optima (and the ratios to them) are None for envs that are not hexapods or too large for the
exact solver (:func:`optimum_missing`), and a ratio also where its optimum is not positive.

Batches. Runs that differ only in their seed, of a learner that :mod:`agents.batched` batches
over seeds on an env variant it supports, can learn together (:func:`plan` groups them,
:func:`run_batch` runs a group): each row is the row :func:`run` gives for its spec, bit for bit,
apart from ``timing``. There ``train_s`` is the batch's learning time divided by its number of
runs (each run's share), and ``eval_s`` the run's own evaluation time.
"""

from __future__ import annotations

import itertools
import json
import time
import traceback
from collections.abc import Iterable, Iterator, Sequence
from functools import cache, lru_cache
from typing import Any

import numpy as np

from benchmarks.sweep.grid import RunSpec
from benchmarks.sweep.plugins import (
    greedy_controller,
    hexapod_model_or_none,
    make_env,
    make_learner,
    resolve_learner,
)
from benchmarks.sweep.results import make_failure_row, make_row
from hexapod_envs import validation as check


def run_seeds(seed: int) -> tuple[int, list[int]]:
    """Return the learner's seed and the evaluation's reset seeds of a run seed."""
    learner, evaluation = np.random.SeedSequence(seed).spawn(2)
    return int(learner.generate_state(1)[0]), [int(s) for s in evaluation.generate_state(8)]


def build(spec: RunSpec):
    """Build the env and the (untrained) learner of a run; a learner option the learner refuses is a
    ``ValueError`` (:func:`~benchmarks.sweep.plugins.make_learner`)."""
    env = make_env(spec.env, spec.env_options)
    learner_seed, _ = run_seeds(spec.seed)
    return env, make_learner(spec.algo, env, learner_seed, spec.learner_options)


def learning_curve(learner, recorder, points: int) -> dict[str, Any]:
    """Return the run's learning curve, binned to at most ``points`` points.

    Per episode the team return, from the recorder; for a learner that reports no episodes (the
    GA), its per-generation ``history`` of best fitness, labelled with the learner's
    ``fitness_label`` (what its fitness measures) where it has one.
    """
    return episode_curve(learner, recorder.episode_return, points)


def episode_curve(learner, returns: Sequence[float] | np.ndarray, points: int) -> dict[str, Any]:
    """Return the :func:`learning_curve` of the per-episode team ``returns`` (the recorder's)."""
    if len(returns):
        x_label, y_label = "episode", "return"
        y = np.asarray(returns, dtype=np.float64)
        x = np.arange(1, y.size + 1)
    elif getattr(learner, "history", None):
        x_label = "generation"
        y_label = f"best fitness ({getattr(learner, 'fitness_label', 'as the learner defines it')})"
        x = np.array([h["generation"] for h in learner.history])
        y = np.array([h["best"] for h in learner.history], dtype=np.float64)
    else:
        return {"x_label": "episode", "y_label": "return", "x": [], "y": []}
    if y.size > points:
        bins = np.array_split(np.arange(y.size), points)
        x = np.array([x[b[-1]] for b in bins])
        y = np.array([y[b].mean() for b in bins])
    return {"x_label": x_label, "y_label": y_label, "x": x.tolist(), "y": y.tolist()}


def rollout(env, controller, seed: int) -> dict[str, float]:
    """Return one greedy episode from ``reset(seed=seed)``: return, distance, falls and steps.

    Distance is the hexapod's ``displacement`` info (clicks walked, no fall penalty) where the
    env reports it, the reward otherwise.
    """
    observations, _ = env.reset(seed=seed)
    total = distance = falls = steps = 0.0
    while env.agents:
        observations, rewards, _, _, infos = env.step(controller.act(observations))
        reward = float(np.mean(list(rewards.values())))
        info = next(iter(infos.values()), {})
        total += reward
        distance += float(info.get("displacement", reward))
        falls += bool(info.get("fallen", False))
        steps += 1
    return {"return": total, "distance": distance, "falls": falls, "steps": steps}


@lru_cache(maxsize=16)
def optimum(env: str, options_json: str) -> tuple[float | None, float | None, int | None]:
    """Return ``(optimal_gain, optimal_return, horizon)`` of a variant (None when it has none);
    cached, since every seed of a variant shares it."""
    from hexapod_envs.analysis.optimal import best_return, optimal_gain, solvable

    made = make_env(env, json.loads(options_json))
    model = hexapod_model_or_none(made)
    if model is None or not solvable(model):
        return None, None, None
    horizon = int(made.max_cycles)
    return optimal_gain(model), best_return(model, None, horizon), horizon


def optimum_missing(env: str, options: dict[str, Any]) -> str | None:
    """Why a variant has no optimum (None when it has one), for where it would be shown."""
    from hexapod_envs.analysis.optimal import solvable, unsolvable_reason

    model = hexapod_model_or_none(make_env(env, options))
    if model is None:
        return "no exact optimum: not a hexapod env"
    return None if solvable(model) else unsolvable_reason(model)


def _ratio(value: float, best: float | None) -> float | None:
    return None if best is None or best <= 0 else value / best


def evaluate(spec: RunSpec, controller, seeds: list[int]) -> dict[str, Any]:
    """Return the metrics of a greedy controller on the run's env variant (see the module
    docstring)."""
    env = make_env(spec.env, spec.env_options)
    episodes = [rollout(env, controller, seeds[0] + i) for i in range(spec.eval_rollouts)]
    long_env = make_env(spec.env, {**spec.env_options, "max_cycles": spec.eval_steps})
    long = [rollout(long_env, controller, seeds[1] + i) for i in range(spec.eval_rollouts)]
    steps = sum(r["steps"] for r in long)
    greedy_return = float(np.mean([r["return"] for r in episodes]))
    reward_rate = sum(r["return"] for r in long) / steps
    gain, best, _ = optimum(spec.env, json.dumps(spec.env_options, sort_keys=True))
    return {
        "greedy_return": greedy_return,
        "optimal_return": best,
        "return_ratio": _ratio(greedy_return, best),
        "speed": sum(r["distance"] for r in long) / steps,
        "reward_rate": reward_rate,
        "fall_rate": sum(r["falls"] for r in long) / steps,
        "optimal_gain": gain,
        "speed_ratio": _ratio(reward_rate, gain),
    }


def train(spec: RunSpec, progress_bar: bool = False):
    """Build and train a run's learner; returns ``(learner, curve, seconds)``."""
    return learn(spec, *build(spec), progress_bar=progress_bar)


def learn(spec: RunSpec, env, learner, progress_bar: bool = False):
    """Train ``learner`` (:func:`build`'s for ``spec``) on ``env`` for the spec's budget; returns
    ``(learner, curve, seconds)``."""
    from agents.callbacks import CurveRecorder

    recorder = CurveRecorder()
    start = time.perf_counter()
    learner.learn(env, **spec.budget, callbacks=[recorder], progress_bar=progress_bar)
    seconds = time.perf_counter() - start
    return learner, learning_curve(learner, recorder, spec.curve_points), seconds


def run(spec: RunSpec | dict[str, Any]) -> dict[str, Any]:
    """Run one spec (a :class:`RunSpec` or its dict) and return its results row."""
    if isinstance(spec, dict):
        spec = RunSpec.from_dict(spec)
    env, learner = build(spec)
    learner, curve, train_s = learn(spec, env, learner)
    return results_row(spec, greedy_controller(spec.algo, learner, env), curve, train_s)


def results_row(spec: RunSpec, controller, curve: dict[str, Any], train_s: float) -> dict[str, Any]:
    """Return the results row of a run whose learner, trained in ``train_s`` seconds with the
    learning curve ``curve``, has the greedy ``controller``: evaluate it (``timing``: ``train_s``
    and the evaluation's ``eval_s``)."""
    start = time.perf_counter()
    metrics = evaluate(spec, controller, run_seeds(spec.seed)[1])
    timing = {"train_s": train_s, "eval_s": time.perf_counter() - start}
    return make_row(spec.key, spec.to_dict(), metrics, curve, timing)


BATCH_SIZE = 64
"""At most this many runs learn in one batch (a sweep killed mid-batch loses at most that many
runs per worker)."""


def seedless(spec: RunSpec) -> str:
    """What a spec fixes apart from its seed (canonical JSON): the runs of a batch share it."""
    return json.dumps({**spec.to_dict(), "seed": None}, sort_keys=True)


def can_batch(spec: RunSpec) -> bool:
    """Whether the spec's learner learns batched over seeds on its env variant
    (:func:`agents.batched.batchable`)."""
    return _batchable(spec.algo, spec.env, json.dumps(spec.env_options, sort_keys=True))


@cache
def _batchable(algo: str, env: str, options_json: str) -> bool:
    """:func:`can_batch` of a (learner, variant); cached, since making the env costs far more
    than planning its runs, and every block of a streamed sweep asks again."""
    from agents.batched import batchable

    return batchable(resolve_learner(algo), make_env(env, json.loads(options_json)))


def plan(
    specs: Sequence[RunSpec], workers: int = 1, batch_size: int = BATCH_SIZE
) -> list[list[RunSpec]]:
    """Return the tasks that run ``specs``: lists of specs, in the order of their first spec.

    The specs that differ only in their seed (:func:`seedless`) and :func:`can_batch` form a
    group, split into batches of consecutive specs of near-equal sizes: at most ``batch_size``
    each, and at least ``ceil(workers / groups)`` batches per group when it has the runs (so that
    every worker gets a share). Every other spec, and a group of one, is a task of its own.
    """
    check.integer("batch_size", batch_size, 1)
    groups: dict[str, list[RunSpec]] = {}
    for spec in specs:
        groups.setdefault(seedless(spec), []).append(spec)
    batched = {key for key, group in groups.items() if len(group) > 1 and can_batch(group[0])}
    share = -(-workers // len(batched)) if batched else 1  # batches per group, to busy every worker
    tasks = []
    for key, group in groups.items():
        if key in batched:
            n = max(-(-len(group) // batch_size), min(len(group), share))
            bounds = [len(group) * i // n for i in range(n + 1)]
            tasks += [group[a:b] for a, b in itertools.pairwise(bounds)]
        else:
            tasks += [[spec] for spec in group]
    position = {spec.key: i for i, spec in enumerate(specs)}
    return sorted(tasks, key=lambda task: position[task[0].key])


def tabular_cost(steps: int, batch: int | None = None) -> float:
    """Estimated CPU seconds of a tabular learner's run of ``steps`` env steps on a small variant:
    its share of a batch of ``batch`` runs learned together (None: a run of its own), as measured
    on this package's machine (alone 0.95 s per 3000 steps; in a batch, 0.35 s + 2 ms a run)."""
    share = steps / 3000
    return 0.95 * share if batch is None else (0.35 + 0.002 * batch) * share / batch


def run_cost(spec: RunSpec, batch: int | None = None) -> float:
    """Estimated CPU seconds of a run as :func:`tabular_cost` (a budget of episodes counted in
    steps of the variant's episode length), or of the GA's generations: what weighs a sweep's
    progress bar (its time left is the work left at the rate measured so far)."""
    if "generations" in spec.budget:
        return 0.2 + 0.025 * spec.budget["generations"]
    steps = spec.budget.get("steps")
    if steps is None:
        steps = spec.budget["episodes"] * _episode_length(
            spec.env, json.dumps(spec.env_options, sort_keys=True)
        )
    return tabular_cost(steps, batch)


@cache
def _episode_length(env: str, options_json: str) -> int:
    """The ``max_cycles`` of a variant (cached per variant, as :func:`_batchable`)."""
    return int(getattr(make_env(env, json.loads(options_json)), "max_cycles", 1))


def task_cost(task: Sequence[RunSpec]) -> float:
    """Estimated CPU seconds of a task of :func:`plan` (:func:`run_cost` of its runs)."""
    batch = len(task) if len(task) > 1 else None
    return sum(run_cost(spec, batch) for spec in task)


BLOCK_RUNS = 100_000
"""A streamed sweep is planned a block of whole seeds at a time, of at most ``BATCH_SIZE`` seeds
and (where a seed has fewer runs) about this many runs."""


def plan_stream(
    specs: Iterable[RunSpec], workers: int = 1, batch_size: int = BATCH_SIZE
) -> Iterator[list[RunSpec]]:
    """Yield the tasks of :func:`plan` for specs that come seed by seed (as :class:`Runs` gives
    them), planned a block of consecutive seeds at a time (:data:`BLOCK_RUNS`): the tasks of ten
    million runs are never all held at once. A batch never spans two blocks."""
    block: list[RunSpec] = []
    seeds = 0
    for spec in specs:
        if block and spec.seed != block[-1].seed:
            seeds += 1
            if seeds >= batch_size or len(block) >= BLOCK_RUNS:
                yield from plan(block, workers, batch_size)
                block, seeds = [], 0
        block.append(spec)
    if block:
        yield from plan(block, workers, batch_size)


def train_batch(specs: Sequence[RunSpec]) -> tuple[list[tuple[Any, dict[str, Any]]], float]:
    """Train specs that differ only in their seed in one batch (:func:`run_batch`'s learning):
    each run's ``(learner, learning curve)``, and the batch's learning time. Specs that
    :func:`can_batch` rejects raise learn_seeds's ValueError."""
    from agents.batched import learn_seeds

    if not specs or len({seedless(s) for s in specs}) != 1:
        raise ValueError(
            f"specs: expected runs that differ only in their seed, got {[s.name for s in specs]}"
        )
    first = specs[0]
    env = make_env(first.env, first.env_options)
    start = time.perf_counter()
    learners, returns = learn_seeds(
        resolve_learner(first.algo),
        env,
        [run_seeds(s.seed)[0] for s in specs],
        record="returns",
        **first.budget,
        **first.learner_options,
    )
    seconds = time.perf_counter() - start
    curves = [
        episode_curve(learner, episode_returns, spec.curve_points)
        for spec, learner, episode_returns in zip(specs, learners, returns, strict=True)
    ]
    return list(zip(learners, curves, strict=True)), seconds


def run_batch(specs: Sequence[RunSpec | dict[str, Any]]) -> list[dict[str, Any]]:
    """Return the rows of specs that differ only in their seed, learned in one batch; each row is
    :func:`run`'s for its spec apart from ``timing`` (see the module docstring). Specs that
    :func:`can_batch` rejects raise learn_seeds's ValueError."""
    specs = [RunSpec.from_dict(s) if isinstance(s, dict) else s for s in specs]
    trained, seconds = train_batch(specs)
    env = make_env(specs[0].env, specs[0].env_options)
    return [
        results_row(spec, greedy_controller(spec.algo, learner, env), curve, seconds / len(specs))
        for spec, (learner, curve) in zip(specs, trained, strict=True)
    ]


def run_task(specs: Sequence[RunSpec | dict[str, Any]]) -> list[dict[str, Any]]:
    """Return the rows of one task of :func:`plan` (a batch, or one spec: :func:`run`)."""
    return run_batch(specs) if len(specs) > 1 else [run(specs[0])]


def run_task_or_fail(specs: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """Return :func:`run_task`'s rows, or where it raises, a failure row per run of the task
    (:func:`~benchmarks.sweep.results.make_failure_row`: the error and the traceback; a batch
    that raises fails every run of it)."""
    try:
        return run_task(specs)
    except Exception as error:
        detail = traceback.format_exc()
        line = f"{type(error).__name__}: {error}".splitlines()[0]
        if len(specs) > 1:
            line += f" (in a batch of {len(specs)} runs learned together)"
        return [make_failure_row(RunSpec.from_dict(spec).key, spec, line, detail) for spec in specs]
