"""Where runs execute: a local process pool (the default) or a Ray cluster.

Both take a picklable top-level function and a list of items and yield ``(index, result)`` as
runs complete, in whatever order they complete (an item may be several runs, a batch, whose
result is their rows); a run that raises stops the iteration with :class:`RunFailed` (carrying
the worker's traceback), and leaving the iteration early (Ctrl-C, an error) stops the work still
running. Runs are deterministic functions of their items, so the two executors give the same
results.
"""

from __future__ import annotations

import multiprocessing
import os
import signal
import threading
import time
import traceback
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from typing import Any

from hexapod_envs import validation as check

EXECUTORS = ("local", "ray")

Item = Any
Outcome = tuple[bool, Any]  # (True, result) or (False, formatted traceback)


class RunFailed(RuntimeError):
    """A run raised; ``index`` is its item's index and ``detail`` the worker's traceback."""

    def __init__(self, index: int, detail: str) -> None:
        super().__init__(f"run {index} failed:\n{detail}")
        self.index = index
        self.detail = detail


def call(fn: Callable[[Item], Any], item: Item) -> Outcome:
    """Run ``fn(item)`` in a worker, returning the error as text (exceptions of arbitrary
    classes need not unpickle in the parent)."""
    try:
        return True, fn(item)
    except Exception:
        return False, traceback.format_exc()


def _watch_parent(parent: int) -> None:
    """In a pool worker: exit as soon as the sweep process is gone (killed with SIGKILL, a
    worker would otherwise wait forever for work that never comes), and leave Ctrl-C to the
    sweep, which stops its workers itself."""

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(0.5)
        os._exit(1)

    os.environ.setdefault("OMP_NUM_THREADS", "1")  # small networks: threads only contend
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the sweep's to handle
    threading.Thread(target=watch, name="parent-watchdog", daemon=True).start()


class LocalExecutor:
    """A pool of ``workers`` spawned processes on this machine (default: one per CPU).

    ``workers`` is also how many items run at once (what a sweep splits its batches for).
    """

    def __init__(self, workers: int | None = None) -> None:
        workers = check.optional_integer("workers", workers, 1)
        self.workers = workers or os.cpu_count() or 1

    def map_unordered(
        self, fn: Callable[[Item], Any], items: Sequence[Item]
    ) -> Iterator[tuple[int, Any]]:
        if not items:
            return
        others = set(multiprocessing.active_children())
        pool = ProcessPoolExecutor(
            max_workers=min(self.workers, len(items)),
            mp_context=multiprocessing.get_context("spawn"),
            initializer=_watch_parent,
            initargs=(os.getpid(),),
        )
        finished = False
        try:
            futures = {pool.submit(call, fn, item): i for i, item in enumerate(items)}
            pending = set(futures)
            while pending:
                done, pending = wait(pending, return_when=FIRST_COMPLETED)
                for future in sorted(done, key=futures.get):
                    ok, value = future.result()
                    if not ok:
                        raise RunFailed(futures[future], value)
                    yield futures[future], value
            finished = True
        finally:
            pool.shutdown(wait=finished, cancel_futures=True)
            if not finished:  # runs still going: stop them rather than wait for them
                for worker in set(multiprocessing.active_children()) - others:
                    worker.terminate()
                pool.shutdown(wait=True)


class RayExecutor:
    """Ray tasks of one CPU each: on the cluster at ``address`` (``"auto"``, ``"ray://..."`` or
    ``host:port``), or on a local Ray instance of ``num_cpus`` CPUs started for the sweep.

    When Ray is already initialised in this process (a test fixture, a notebook), that instance
    is used and left running.
    """

    def __init__(self, address: str | None = None, num_cpus: int | None = None) -> None:
        self.address = address
        self.num_cpus = num_cpus or 2

    @property
    def workers(self) -> int:
        """How many items run at once, as far as a sweep splits its batches: ``num_cpus`` (for a
        cluster, the ``--workers`` given; default 2)."""
        return self.num_cpus

    def map_unordered(
        self, fn: Callable[[Item], Any], items: Sequence[Item]
    ) -> Iterator[tuple[int, Any]]:
        if not items:
            return
        try:
            import ray
        except ImportError:
            raise RuntimeError(
                "executor 'ray': Ray is not installed (pip install 'hexapod-gaits[ray]')"
            ) from None
        started = not ray.is_initialized()
        if started:
            if self.address:
                ray.init(address=self.address, log_to_driver=False)
            else:
                ray.init(num_cpus=self.num_cpus, include_dashboard=False, log_to_driver=False)
        try:
            task = ray.remote(num_cpus=1, max_retries=0)(call)
            refs = {task.remote(fn, item): i for i, item in enumerate(items)}
            pending = list(refs)
            try:
                while pending:
                    done, pending = ray.wait(pending, num_returns=1)
                    ok, value = ray.get(done[0])
                    if not ok:
                        raise RunFailed(refs[done[0]], value)
                    yield refs[done[0]], value
            finally:
                for ref in pending:
                    ray.cancel(ref, force=True)
        finally:
            if started:
                ray.shutdown()


def make_executor(name: str, workers: int | None = None, address: str | None = None):
    """The executor called ``name`` (``"local"`` or ``"ray"``)."""
    if name == "local":
        if address is not None:
            raise ValueError("address: only the 'ray' executor connects to a cluster")
        return LocalExecutor(workers)
    if name == "ray":
        return RayExecutor(address, workers)
    raise ValueError(f"executor: expected one of {EXECUTORS}, got {name!r}")
