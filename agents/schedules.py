"""Exploration schedules: ``p_explore`` as a function of the progress through a ``learn()`` run.

A schedule maps ``progress`` in ``[0, 1]`` (the elapsed fraction of the budget that ``learn()`` was
given, in steps or episodes) to a probability. So one schedule spans whatever budget a run has: the
paper's linear ``p_explore`` (Figure 5, bottom) falls from ``start`` to zero at the end of the run,
whether the run is 3000 steps or 300 episodes.

Schedules are frozen dataclasses, validated on construction, and round-trip through
:meth:`Schedule.to_dict` / :func:`schedule_from_dict` (JSON-able, for the learners' save files).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any, ClassVar

from hexapod_envs import validation as check


def _probability(name: str, value: Any, *, positive: bool = False) -> float:
    return check.number(name, value, 0.0, 1.0, low_open=positive)


class Schedule:
    """``p_explore = schedule(progress)`` for ``progress`` in ``[0, 1]``."""

    kind: ClassVar[str]

    def __call__(self, progress: float) -> float:
        return self.value(min(max(float(progress), 0.0), 1.0))

    def value(self, progress: float) -> float:
        raise NotImplementedError

    def to_dict(self) -> dict[str, Any]:
        return {"kind": self.kind, **asdict(self)}


@dataclass(frozen=True)
class ConstantSchedule(Schedule):
    """A fixed ``p_explore``."""

    kind: ClassVar[str] = "constant"
    p: float = 0.1

    def __post_init__(self) -> None:
        _probability("p", self.p)

    def value(self, progress: float) -> float:
        return self.p


@dataclass(frozen=True)
class LinearSchedule(Schedule):
    """Linear from ``start`` to ``end`` over the first ``fraction`` of the run, then ``end``.

    The defaults are the paper's schedule: from 1 down to 0 at the very end of the run.
    """

    kind: ClassVar[str] = "linear"
    start: float = 1.0
    end: float = 0.0
    fraction: float = 1.0

    def __post_init__(self) -> None:
        _probability("start", self.start)
        _probability("end", self.end)
        _probability("fraction", self.fraction, positive=True)

    def value(self, progress: float) -> float:
        t = min(progress / self.fraction, 1.0)
        return self.start + t * (self.end - self.start)


@dataclass(frozen=True)
class ExponentialSchedule(Schedule):
    """Geometric decay from ``start`` to ``end``: ``start * (end / start) ** progress``."""

    kind: ClassVar[str] = "exponential"
    start: float = 1.0
    end: float = 0.01

    def __post_init__(self) -> None:
        _probability("start", self.start, positive=True)
        _probability("end", self.end, positive=True)

    def value(self, progress: float) -> float:
        return self.start * (self.end / self.start) ** progress


@dataclass(frozen=True)
class FloorSchedule(Schedule):
    """Another schedule, never below ``floor`` (an epsilon floor)."""

    kind: ClassVar[str] = "floor"
    schedule: Schedule = LinearSchedule()
    floor: float = 0.05

    def __post_init__(self) -> None:
        if not isinstance(self.schedule, Schedule):
            raise ValueError(f"schedule: expected a Schedule, got {self.schedule!r}")
        _probability("floor", self.floor)

    def value(self, progress: float) -> float:
        return max(self.floor, self.schedule.value(progress))

    def to_dict(self) -> dict[str, Any]:
        return {"kind": self.kind, "schedule": self.schedule.to_dict(), "floor": self.floor}


SCHEDULES: dict[str, type[Schedule]] = {
    cls.kind: cls for cls in (ConstantSchedule, LinearSchedule, ExponentialSchedule, FloorSchedule)
}


def schedule_from_dict(data: dict[str, Any]) -> Schedule:
    """Rebuild a schedule written by :meth:`Schedule.to_dict`; ValueError for anything else."""
    if not isinstance(data, dict):
        raise ValueError(f"exploration: expected a schedule's dict, got {data!r:.80}")
    data = dict(data)
    kind = data.pop("kind", None)
    if kind not in SCHEDULES:
        raise ValueError(f"schedule kind: expected one of {sorted(SCHEDULES)}, got {kind!r}")
    if kind == FloorSchedule.kind:
        data["schedule"] = schedule_from_dict(data["schedule"])
    fields = set(SCHEDULES[kind].__dataclass_fields__)
    if set(data) - fields:
        raise ValueError(f"exploration: unknown field(s) {sorted(set(data) - fields)} of {kind!r}")
    return SCHEDULES[kind](**data)
