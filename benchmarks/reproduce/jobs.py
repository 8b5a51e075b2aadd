"""The reproduction's units of work, and running them on a pool of processes.

A :class:`Job` is a call of a top-level function on plain arguments, with an estimate of what it
costs; its result is plain data (numbers, strings, lists, dicts), so that it comes back from a
worker process unchanged. Jobs are deterministic functions of their arguments: where a job runs
changes nothing in its result.
"""

from __future__ import annotations

import importlib
import time
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from typing import Any

from benchmarks.sweep.executors import LocalExecutor


@dataclass(frozen=True)
class Job:
    """``function(*args)``, with ``function`` named as ``"module:name"`` (so that a worker can
    import it). ``cost`` estimates its seconds on one idle core: the pool starts the dearest jobs
    first, and the progress bar advances by a job's cost when it ends."""

    label: str
    function: str
    args: tuple = field(default_factory=tuple)
    cost: float = 1.0

    def __call__(self) -> Any:
        module, _, name = self.function.partition(":")
        return getattr(importlib.import_module(module), name)(*self.args)


@dataclass
class Seconds:
    """Time taken: ``cpu`` (what it would take on an idle core, whatever else the machine runs)
    and ``wall`` (as it ran; more than ``cpu`` when other processes took the cores)."""

    cpu: float = 0.0
    wall: float = 0.0

    def __iadd__(self, other: Seconds) -> Seconds:
        self.cpu += other.cpu
        self.wall += other.wall
        return self


class Timer:
    """``with Timer() as t: ...`` leaves the block's :class:`Seconds` in ``t.seconds``."""

    def __enter__(self) -> Timer:
        self._start = (time.process_time(), time.perf_counter())
        return self

    def __exit__(self, *_) -> None:
        cpu, wall = self._start
        self.seconds = Seconds(time.process_time() - cpu, time.perf_counter() - wall)


def call(job: Job) -> tuple[Seconds, Any]:
    """Run ``job`` (the pool's picklable entry point): the seconds it took and its result."""
    with Timer() as timer:
        result = job()
    return timer.seconds, result


def run_jobs(jobs: Sequence[Job], workers: int) -> Iterator[tuple[int, tuple[Seconds, Any]]]:
    """Yield ``(index, (seconds, result))`` of every job as it ends: on a pool of ``workers``
    processes, dearest first, or one after the other in this process (``workers=1``)."""
    order = sorted(range(len(jobs)), key=lambda i: -jobs[i].cost)
    ordered = [jobs[i] for i in order]
    if workers > 1:
        outcomes = LocalExecutor(workers).map_unordered(call, ordered)
    else:
        outcomes = enumerate(map(call, ordered))
    for index, result in outcomes:
        yield order[index], result


def weight(job: Job) -> int:
    """Return a job's share of the progress bar: its cost in milliseconds (integers add up
    exactly)."""
    return max(1, round(1000 * job.cost))


def progress_bar(jobs: Sequence[Job]):
    """Return a tqdm bar over the jobs' total :func:`weight`, in percent (its rate and time left
    follow the work actually done, weighted by cost); advance it by a job's weight when the job
    ends."""
    from tqdm.auto import tqdm

    return tqdm(
        total=sum(weight(job) for job in jobs),
        desc="reproduce",
        bar_format="{desc}: {percentage:3.0f}%|{bar}| [{elapsed}<{remaining}]{postfix}",
    )
