"""Where runs execute: a local process pool (the default) or a Ray cluster.

Both take a picklable top-level function and an iterable of items and yield ``(index, result)``
as runs complete, in whatever order they complete (an item may be several runs, a batch, whose
result is their rows; ``index`` counts the items from 0 in the order given). Items are drawn from
the iterable as workers come free, a few ahead of them, so a stream of millions of items is
never held at once. A run that raises stops the iteration with :class:`RunFailed` (carrying the
worker's traceback), or, for an ``OSError`` (a full disk), with that error itself; leaving the
iteration early (Ctrl-C, an error) stops the work still running. Runs are deterministic functions
of their items, so the two executors give the same results.
"""

from __future__ import annotations

import itertools
import multiprocessing
import os
import signal
import socket
import threading
import time
import traceback
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from typing import Any

from hexapod_envs import validation as check

EXECUTORS = ("local", "ray")

Item = Any
Outcome = tuple[bool, Any]  # (True, result) or (False, formatted traceback)

AHEAD = 2
"""Items in flight per worker: one running, the next one waiting beside it."""


class RunFailed(RuntimeError):
    """A run raised; ``index`` is its item's index and ``detail`` the worker's traceback."""

    def __init__(self, index: int, detail: str) -> None:
        super().__init__(f"run {index} failed:\n{detail}")
        self.index = index
        self.detail = detail


def call(fn: Callable[[Item], Any], item: Item) -> Outcome:
    """Run ``fn(item)`` in a worker, returning the error as text (exceptions of arbitrary
    classes need not unpickle in the parent), or an ``OSError`` as a plain ``OSError`` (the
    parent raises it: a file that cannot be written is the user's to fix, not a traceback)."""
    try:
        return True, fn(item)
    except OSError as error:
        return False, OSError(error.errno, error.strerror or str(error), error.filename)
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


def _unordered(
    items: Iterator[tuple[int, Item]],
    ahead: int,
    submit: Callable[[Item], Any],
    wait_done: Callable[[list], Any],
    outcome: Callable[[Any], Outcome],
    pending: dict,
) -> Iterator[tuple[int, Any]]:
    """``(index, result)`` of the ``(index, item)`` s of ``items`` as they complete, with at most
    ``ahead`` of them submitted at a time: ``submit(item)`` starts one and gives its handle,
    ``wait_done(handles)`` waits for some to complete and gives those, ``outcome(handle)`` is its
    :func:`call`'s outcome. ``pending`` (handle -> index) holds the handles still running."""
    for index, item in itertools.islice(items, ahead):
        pending[submit(item)] = index
    while pending:
        for handle in sorted(wait_done(list(pending)), key=pending.get):
            index = pending.pop(handle)
            ok, value = outcome(handle)
            if not ok:
                if isinstance(value, OSError):
                    raise value
                raise RunFailed(index, value)
            yield index, value
            for next_index, item in itertools.islice(items, 1):
                pending[submit(item)] = next_index


class Executor:
    """Where runs execute; ``workers`` is how many items run at once (what a sweep splits its
    batches for)."""

    workers: int

    def map_unordered(
        self, fn: Callable[[Item], Any], items: Iterable[Item]
    ) -> Iterator[tuple[int, Any]]:
        """Yield ``(index, fn(item))`` for every item, as they complete (see the module docstring);
        nothing starts (no pool, no connection) for no items."""
        numbered = enumerate(items)
        first = next(numbered, None)
        if first is not None:
            yield from self._map(fn, itertools.chain([first], numbered))

    def _map(
        self, fn: Callable[[Item], Any], numbered: Iterator[tuple[int, Item]]
    ) -> Iterator[tuple[int, Any]]:
        raise NotImplementedError


class LocalExecutor(Executor):
    """A pool of ``workers`` spawned processes on this machine (default: one per CPU).

    ``workers`` is also how many items run at once (what a sweep splits its batches for).
    """

    def __init__(self, workers: int | None = None) -> None:
        workers = check.optional_integer("workers", workers, 1)
        self.workers = workers or os.cpu_count() or 1

    def _map(
        self, fn: Callable[[Item], Any], numbered: Iterator[tuple[int, Item]]
    ) -> Iterator[tuple[int, Any]]:
        others = set(multiprocessing.active_children())
        pool = ProcessPoolExecutor(
            max_workers=self.workers,  # started as work comes (the spawn context does)
            mp_context=multiprocessing.get_context("spawn"),
            initializer=_watch_parent,
            initargs=(os.getpid(),),
        )
        finished = False
        try:
            yield from _unordered(
                numbered,
                AHEAD * self.workers,
                lambda item: pool.submit(call, fn, item),
                lambda futures: wait(futures, return_when=FIRST_COMPLETED)[0],
                lambda future: future.result(),
                {},
            )
            finished = True
        finally:
            pool.shutdown(wait=finished, cancel_futures=True)
            if not finished:  # runs still going: stop them rather than wait for them
                for worker in set(multiprocessing.active_children()) - others:
                    worker.terminate()
                pool.shutdown(wait=True)


class RayExecutor(Executor):
    """Ray tasks of one CPU each: on the cluster at ``address`` (``"auto"``, ``"ray://..."`` or
    ``host:port``), or on a local Ray instance of ``num_cpus`` CPUs (default 2) started for the
    sweep. Every node needs this package installed (the same version); the rows come back to the
    process that runs the sweep, which alone writes the results file.

    When Ray is already initialised in this process (a test fixture, a notebook), that instance
    is used and left running; one this executor started is shut down when its iteration ends.
    """

    def __init__(self, address: str | None = None, num_cpus: int | None = None) -> None:
        self.address = address
        self.num_cpus = check.optional_integer("workers", num_cpus, 1)
        self._started = False
        if address:
            self._check_reachable()

    @property
    def workers(self) -> int:
        """How many items run at once, as far as a sweep splits its batches: ``num_cpus`` when
        given, else a cluster's CPUs (asking connects to it), else 2."""
        if self.num_cpus is not None:
            return self.num_cpus
        if not self.address:
            return 2
        return self._cpus()

    def _ray(self):
        """The ``ray`` module, connected to the cluster (or a local instance started)."""
        try:
            import ray
        except ImportError:
            raise RuntimeError(
                "executor 'ray': Ray is not installed (pip install 'hexapod-gaits[ray]')"
            ) from None
        if not ray.is_initialized():
            if self.address:
                try:
                    ray.init(address=self.address, log_to_driver=False)
                except (ConnectionError, ValueError) as error:
                    raise ValueError(
                        f"address: no Ray cluster at {self.address!r} ({error}); start one with "
                        "'ray start --head'"
                    ) from None
            else:
                ray.init(num_cpus=self.workers, include_dashboard=False, log_to_driver=False)
            self._started = True
        return ray

    def _check_reachable(self, timeout: float = 10.0) -> None:
        """For a ``host:port`` address, raise ``ValueError`` unless something listens there (Ray
        itself would wait for it for ever)."""
        host, _, port = self.address.rpartition(":")
        if "://" in self.address or not host or not port.isdigit():
            return
        try:
            socket.create_connection((host, int(port)), timeout=timeout).close()
        except OSError as error:
            raise ValueError(
                f"address: no Ray cluster answers at {self.address!r} ({error}); start one with "
                "'ray start --head'"
            ) from None

    def _cpus(self) -> int:
        return max(1, int(self._ray().cluster_resources().get("CPU", 1)))

    def _map(
        self, fn: Callable[[Item], Any], numbered: Iterator[tuple[int, Item]]
    ) -> Iterator[tuple[int, Any]]:
        ray = self._ray()
        try:
            task = ray.remote(num_cpus=1, max_retries=0)(call)
            pending: dict = {}
            try:
                yield from _unordered(
                    numbered,
                    AHEAD * self._cpus(),
                    lambda item: task.remote(fn, item),
                    lambda refs: ray.wait(refs, num_returns=1)[0],
                    ray.get,
                    pending,
                )
            finally:
                for ref in pending:
                    ray.cancel(ref, force=True)
        finally:
            if self._started:
                ray.shutdown()
                self._started = False


def make_executor(name: str, workers: int | None = None, address: str | None = None):
    """Return the executor called ``name`` (``"local"`` or ``"ray"``)."""
    if name == "local":
        if address is not None:
            raise ValueError("address: only the 'ray' executor connects to a cluster")
        return LocalExecutor(workers)
    if name == "ray":
        return RayExecutor(address, workers)
    raise ValueError(f"executor: expected one of {EXECUTORS}, got {name!r}")
