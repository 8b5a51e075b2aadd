"""The reproduction's stages as jobs on a pool of processes, with one honest progress bar.

Every stage is a list of :class:`~benchmarks.reproduce.jobs.Job` s; all jobs of all stages go to
one pool, the dearest first, and a stage's tables and figures are written as soon as its last job
is done and the stages it reads have finished (while the pool works on). The progress bar advances
by each job's estimated cost, so its time left is the work left at the rate measured so far.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from agents.registry import TABULAR_LEARNERS
from benchmarks.reproduce import baselines, damage, physics, report, sensitivity
from benchmarks.reproduce.effort import Effort
from benchmarks.reproduce.jobs import Job, Seconds, Timer, progress_bar, run_jobs, weight


@dataclass
class Stage:
    """Jobs, and what to make of their results (in the jobs' order) once all are done and the
    stages named in ``needs`` have finished: ``finish(results, finished)``, with ``finished`` what
    the finished stages made, by name."""

    name: str
    jobs: list[Job]
    finish: Callable[[list[Any], dict[str, Any]], Any]
    needs: tuple[str, ...] = ()


@dataclass
class StageTime(Seconds):
    """A stage's :class:`Seconds` (its jobs' and its tables' and figures'), and ``done``: the wall
    seconds from the start of the run to the end of its finish."""

    done: float = 0.0


def stages(
    out: Path, effort: Effort, seed: int, seeds: int, learners: Sequence[str] = ()
) -> list[Stage]:
    """The stages of a reproduction. Everything random derives from ``seed``: the GA's seed and
    the random initial condition of its gait diagram, the Kafka run (the sweep run of
    ``cooperative_q`` with that seed), and every other experiment's seeds ``seed, seed + 1, ...``.
    The baselines run the package's learners and ``learners`` (:func:`baselines.learners`).
    """
    where = str(out)
    baseline_runs = baselines.specs(effort, seed, seeds, extra=learners)

    def finish_baselines(results: list, _) -> dict:
        rows = [row for result in results for row in result]
        random = baselines.random_rows(seed, seeds, effort.long_run_steps)
        return {**baselines.write(rows, random, seed, out), "runs": rows}

    def finish_damage(results: list, finished: dict) -> dict:
        rows = [row for result in results for row in result]
        runs = finished["baselines"]["runs"]
        clean = [r for r in runs if r["spec"]["algo"] in TABULAR_LEARNERS]
        return damage.write(rows, clean, seed, out)

    def finish_sensitivity(results: list, _) -> dict:
        rows = sensitivity.summarise(results, seed)
        return {"rows": rows, "files": sensitivity.write(rows, out)}

    def finish_physics(results: list, finished: dict) -> dict:
        return physics.write(results, finished["Figure 3"]["figure3"], effort, seed, out)

    # estimated CPU seconds (the GA stops at the symmetry bound after about 70 generations)
    costs = {"figure3": 0.1 * min(effort.generations, 70) + 0.6 * effort.sweeps + 2.0, "kafka": 2.3}
    return [
        Stage(
            "Figure 3",
            [
                Job(
                    "the GA on Cruse, then unshared tables",
                    "benchmarks.reproduce.figure3:job",
                    (seed, effort.generations, effort.sweeps, where),
                    costs["figure3"],
                )
            ],
            lambda results, _: results[0],
        ),
        Stage(
            "Figures 5 and 6",
            [
                Job(
                    "cooperative Q-learning on Kafka",
                    "benchmarks.reproduce.figure5:job",
                    (seed, effort.long_run_steps, where),
                    costs["kafka"],
                )
            ],
            lambda results, _: results[0],
        ),
        Stage("baselines", baselines.jobs(baseline_runs), finish_baselines),
        Stage(
            "sensitivity",
            sensitivity.jobs(seed, effort.sensitivity_seeds, effort.steps, effort.long_run_steps),
            finish_sensitivity,
        ),
        Stage("noise and damage", damage.jobs(effort, seed), finish_damage, ("baselines",)),
        Stage("physics", physics.jobs(effort, seed, seeds, out), finish_physics, ("Figure 3",)),
    ]


def reproduce(
    out: Path, effort: Effort, seed: int, seeds: int, workers: int, learners: Sequence[str] = ()
) -> tuple[dict[str, Any], dict[str, StageTime]]:
    """Run every stage into ``out``; returns the headline results (results.json) and the time
    of each stage. ``workers`` only sets how many processes run the jobs; it changes no result."""
    out.mkdir(parents=True, exist_ok=True)
    plan = stages(out, effort, seed, seeds, learners)
    jobs = [job for stage in plan for job in stage.jobs]
    owner = [i for i, stage in enumerate(plan) for _ in stage.jobs]
    results: list[list] = [[None] * len(stage.jobs) for stage in plan]
    position = [sum(len(s.jobs) for s in plan[:i]) for i in range(len(plan))]
    left = [len(stage.jobs) for stage in plan]
    finished: dict[str, Any] = {}
    times = {stage.name: StageTime() for stage in plan}

    def finish_ready() -> None:
        """Finish every stage whose jobs are done and whose needs have finished, in order."""
        for i, s in enumerate(plan):
            if left[i] == 0 and s.name not in finished and set(s.needs) <= set(finished):
                with Timer() as timer:
                    finished[s.name] = s.finish(results[i], finished)
                times[s.name] += timer.seconds
                times[s.name].done = time.perf_counter() - start

    start = time.perf_counter()
    with progress_bar(jobs) as bar:
        finish_ready()  # stages without jobs
        for index, (taken, result) in run_jobs(jobs, workers):
            stage = owner[index]
            results[stage][index - position[stage]] = result
            times[plan[stage].name] += taken
            left[stage] -= 1
            bar.set_postfix_str(f"{plan[stage].name}: {jobs[index].label}", refresh=False)
            bar.update(weight(jobs[index]))
            finish_ready()
        bar.set_postfix_str("report", refresh=True)
        return report.write(out, effort, seed, seeds, finished), times
