"""A throughput row and how it is timed: best wall times, a figure and its floor in turn."""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

from pettingzoo import ParallelEnv

BANK = 64
"""Distinct pre-drawn action sets cycled through while timing."""


@dataclass(frozen=True)
class Row:
    """One figure: ``value`` (in ``unit``) against ``floor``; ``passed``: it meets ``target``."""

    figure: str
    value: float
    unit: str
    floor: float | None
    ratio: float | None
    target: str
    passed: bool

    @classmethod
    def against(
        cls, figure: str, value: float, unit: str, floor: float, least: float | None, of: str
    ) -> Row:
        """Make the row of ``value`` as a ratio to its ``floor``: it passes when the ratio is at
        least ``least`` (the target ``">= {least}x {of}"``); ``least=None``: it is only reported
        (the target ``of`` says why)."""
        ratio = value / floor
        if least is None:
            return cls(figure, value, unit, floor, ratio, of, True)
        return cls(figure, value, unit, floor, ratio, f">= {least:g}x {of}", ratio >= least)


def best_time(run: Callable[[int], object], n: int, repeats: int) -> float:
    """Return the best wall time of ``run(n)`` over ``repeats`` timings, after one warm-up run."""
    return best_times([run], n, repeats)[0]


def best_times(runs: list[Callable[[int], object]], n: int, repeats: int) -> list[float]:
    """Return the :func:`best_time` of each of ``runs``, timed in turn within every repeat, so that
    a figure and its floor see the same spells of a machine whose speed drifts."""
    for run in runs:
        run(max(1, n // 5))
    times = [[] for _ in runs]
    for _ in range(repeats):
        for run, taken in zip(runs, times, strict=True):
            start = time.perf_counter()
            run(n)
            taken.append(time.perf_counter() - start)
    return [min(taken) for taken in times]


def parallel_steps(env: ParallelEnv, bank: list[dict], seed: int) -> Callable[[int], None]:
    """Return ``run(steps)``: ``env`` (reset with ``seed`` now) takes ``steps`` steps of the action
    dicts of ``bank`` in turn, reset when its episode ends."""
    env.reset(seed=seed)

    def run(steps: int) -> None:
        for t in range(steps):
            if not env.agents:
                env.reset()
            env.step(bank[t % len(bank)])

    return run
