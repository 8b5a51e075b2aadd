"""Every option of the treadmill model, validated once when an environment is made (DESIGN 3)."""

from __future__ import annotations

from dataclasses import dataclass, field, fields
from numbers import Real
from typing import Any

import numpy as np

from hexapod_envs.coupling import COUPLINGS
from hexapod_envs.zones import DISCRETIZATIONS, Discretization

BASES = ("cyclic", "goto")
OBS_TYPES = ("multidiscrete", "index", "onehot")
FAULTS = ("stuck", "lifted")
ODOMETERS = ("continuous", "integer")
MAX_LEG_PAIRS = 8


def _number(option: str, value: Any, low: float, high: float = np.inf, *, low_open=False) -> float:
    ok = isinstance(value, Real) and not isinstance(value, bool) and np.isfinite(value)
    ok = ok and (value > low if low_open else value >= low) and value <= high
    if not ok:
        bracket = "(" if low_open else "["
        raise ValueError(f"{option}: expected a number in {bracket}{low}, {high}], got {value!r}")
    return float(value)


@dataclass(frozen=True)
class HexapodConfig:
    """The options of the kinematic treadmill hexapod; see ``HexapodParallelEnv`` for each one."""

    n_pairs: int = 3
    zones: int | Discretization = 3
    basis: str = "cyclic"
    coupling: str | np.ndarray = "full"
    obs_type: str = "multidiscrete"
    init: str | np.ndarray | list[int] = "random"
    p_fail: float = 0.0
    faults: dict[str, str] = field(default_factory=dict)
    fall_penalty: float = 1.0
    clicks_per_stroke: float = 12.0
    terminate_on_fall: bool = False
    slip_std: float = 0.0
    odometer: str = "continuous"

    def __post_init__(self) -> None:
        if (
            not isinstance(self.n_pairs, (int, np.integer))
            or isinstance(self.n_pairs, bool)
            or not 2 <= self.n_pairs <= MAX_LEG_PAIRS
        ):
            raise ValueError(
                f"n_pairs: expected an integer from 2 to {MAX_LEG_PAIRS}, got {self.n_pairs!r}"
            )
        if not isinstance(self.zones, Discretization) and (
            isinstance(self.zones, bool)
            or not isinstance(self.zones, (int, np.integer))
            or self.zones not in DISCRETIZATIONS
        ):
            raise ValueError(f"zones: expected 3, 4 or a Discretization, got {self.zones!r}")
        for option, value, allowed in (
            ("basis", self.basis, BASES),
            ("obs_type", self.obs_type, OBS_TYPES),
            ("odometer", self.odometer, ODOMETERS),
        ):
            if not isinstance(value, str) or value not in allowed:
                raise ValueError(f"{option}: expected one of {allowed}, got {value!r}")
        if isinstance(self.coupling, str) and self.coupling not in COUPLINGS:
            raise ValueError(
                f"coupling: expected 'sparse', 'full' or an adjacency matrix, got {self.coupling!r}"
            )
        _number("p_fail", self.p_fail, 0.0, 1.0)
        _number("fall_penalty", self.fall_penalty, 0.0)
        _number("clicks_per_stroke", self.clicks_per_stroke, 0.0, low_open=True)
        _number("slip_std", self.slip_std, 0.0)
        if not isinstance(self.terminate_on_fall, (bool, np.bool_)):
            raise ValueError(
                f"terminate_on_fall: expected True or False, got {self.terminate_on_fall!r}"
            )
        if not isinstance(self.faults, dict):
            raise ValueError(f"faults: expected a dict leg -> fault, got {self.faults!r}")
        for leg, fault in self.faults.items():
            if fault not in FAULTS:
                raise ValueError(f"faults: leg {leg!r} has fault {fault!r}; allowed: {FAULTS}")
        if "lifted" in self.faults.values() and self.discretization.first_airborne is None:
            raise ValueError("faults: 'lifted' needs a discretization with an airborne zone")

    @classmethod
    def from_options(cls, options: dict[str, Any]) -> HexapodConfig:
        """The configuration of keyword options; an unknown option name is a ``ValueError``."""
        names = tuple(f.name for f in fields(cls))
        unknown = sorted(set(options) - set(names))
        if unknown:
            raise ValueError(f"unknown option(s) {unknown}; the options are {list(names)}")
        return cls(**options)

    @property
    def discretization(self) -> Discretization:
        return self.zones if isinstance(self.zones, Discretization) else DISCRETIZATIONS[self.zones]
