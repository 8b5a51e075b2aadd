"""The reproduction's experiments as jobs on a pool of processes, with one honest progress bar.

Every experiment (:mod:`benchmarks.reproduce.experiments`) gives a list of
:class:`~benchmarks.reproduce.jobs.Job` s; all jobs of all experiments go to one pool, the dearest
first, and an experiment's tables, figures and section are made as soon as its last job is done
and the experiments it needs have finished (while the pool works on). The progress bar advances by
each job's estimated cost, so its time left is the work left at the rate measured so far.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType
from typing import Any

from benchmarks.reproduce import report
from benchmarks.reproduce.experiment import Context, Section
from benchmarks.reproduce.jobs import Seconds, Timer, progress_bar, run_jobs, weight

EFFORTS = ("full", "quick", "smoke")
"""``full`` (the default), ``--quick`` (every experiment on few seeds; of the physics, only the
tripods walking on the body) and ``--smoke`` (for tests: the real code path on budgets too small
to mean anything): the keys of every experiment's ``BUDGETS``."""


@dataclass
class StageTime(Seconds):
    """An experiment's :class:`Seconds` (its jobs' and its finish's), and ``done``: the wall
    seconds from the start of the run to the end of its finish."""

    done: float = 0.0


def contexts(
    experiments: Sequence[ModuleType],
    out: Path,
    effort: str,
    seed: int,
    seeds: int | None,
    learners: Sequence[str] = (),
) -> list[Context]:
    """Each experiment's :class:`Context`: its budget at ``effort``."""
    if effort not in EFFORTS:
        raise ValueError(f"effort: expected one of {', '.join(EFFORTS)}, got {effort!r}")
    return [
        Context(out, seed, seeds, effort, module.BUDGETS[effort], tuple(learners))
        for module in experiments
    ]


def reproduce(
    experiments: Sequence[ModuleType],
    out: Path,
    effort: str,
    seed: int,
    seeds: int | None,
    workers: int,
    learners: Sequence[str] = (),
    only: Sequence[str] | None = None,
) -> tuple[dict[str, Any], dict[str, StageTime]]:
    """Run ``experiments`` (in order; each one's ``NEEDS`` among them) into ``out`` at ``effort``
    and write the report; returns the results (results.json) and the time of each experiment, by
    id. Everything random derives from ``seed``; ``seeds`` is ``--n-seeds`` (None: the budgets');
    ``learners`` are ``--algo``, run by the baselines besides the package's own; ``only`` the
    ids ``--only`` named (None: not given), as the config records them.
    ``workers`` only sets how many processes run the jobs; it changes no result."""
    out.mkdir(parents=True, exist_ok=True)
    given = contexts(experiments, out, effort, seed, seeds, learners)
    plan = [module.jobs(context) for module, context in zip(experiments, given, strict=True)]
    jobs = [job for stage in plan for job in stage]
    owner = [i for i, stage in enumerate(plan) for _ in stage]
    results: list[list] = [[None] * len(stage) for stage in plan]
    position = [sum(len(s) for s in plan[:i]) for i in range(len(plan))]
    left = [len(stage) for stage in plan]
    finished: dict[str, Section] = {}
    times = {module.ID: StageTime() for module in experiments}

    def finish_ready() -> None:
        """Finish every experiment whose jobs are done and whose needs have finished, in order."""
        for i, module in enumerate(experiments):
            needs = getattr(module, "NEEDS", ())
            if left[i] == 0 and module.ID not in finished and set(needs) <= set(finished):
                with Timer() as timer:
                    section = module.finish(
                        results[i], given[i], {need: finished[need] for need in needs}
                    )
                finished[module.ID] = section
                times[module.ID] += timer.seconds
                times[module.ID].done = time.perf_counter() - start

    start = time.perf_counter()
    with progress_bar(jobs) as bar:
        finish_ready()  # experiments without jobs
        for index, (taken, result) in run_jobs(jobs, workers):
            stage = owner[index]
            results[stage][index - position[stage]] = result
            times[experiments[stage].ID] += taken
            left[stage] -= 1
            bar.set_postfix_str(f"{experiments[stage].ID}: {jobs[index].label}", refresh=False)
            bar.update(weight(jobs[index]))
            finish_ready()
        bar.set_postfix_str("report", refresh=True)
        waiting = [module.ID for module in experiments if module.ID not in finished]
        if waiting:
            raise ValueError(f"experiments {', '.join(waiting)}: their NEEDS form a cycle")
        sections = [finished[module.ID] for module in experiments]
        return report.write(experiments, given, sections, only), times
