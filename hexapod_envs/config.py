"""Every option of the treadmill model, validated once when an environment is made."""

from __future__ import annotations

from dataclasses import dataclass, field, fields
from functools import cached_property
from typing import Any

import numpy as np

from hexapod_envs import basis as bases
from hexapod_envs import validation as check
from hexapod_envs.basis import Basis
from hexapod_envs.coupling import COUPLINGS
from hexapod_envs.zones import DISCRETIZATIONS, AlternatingStart, Discretization

OBS_TYPES = ("multidiscrete", "index", "onehot", "padded")
FAULTS = ("stuck", "lifted")
ODOMETERS = ("continuous", "integer")
MAX_LEG_PAIRS = 8
MAX_CLICKS_PER_STROKE = 1e6
MAX_FALL_PENALTY = 1e6
"""In strokes."""
MAX_SLIP_STD = 100.0
"""Bounds that keep every reward and odometer reading a finite float, over any run."""


@dataclass(frozen=True)
class HexapodConfig:
    """The options of the kinematic treadmill hexapod; see ``HexapodParallelEnv`` for each one."""

    n_pairs: int = 3
    zones: int | Discretization = 3
    basis: str | Basis = "cyclic"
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
        check.integer("n_pairs", self.n_pairs, 2, MAX_LEG_PAIRS)
        if isinstance(self.init, AlternatingStart) and len(self.init) != 2 * self.n_pairs:
            object.__setattr__(self, "init", self.init.for_pairs(self.n_pairs))
        if not isinstance(self.zones, Discretization) and (
            not check.is_integer(self.zones) or self.zones not in DISCRETIZATIONS
        ):
            raise ValueError(f"zones: expected 3, 4 or a Discretization, got {self.zones!r}")
        bases.resolve(self.basis, self.discretization)
        check.choice("obs_type", self.obs_type, OBS_TYPES)
        check.choice("odometer", self.odometer, ODOMETERS)
        if isinstance(self.coupling, str) and self.coupling not in COUPLINGS:
            raise ValueError(
                f"coupling: expected 'sparse', 'full' or an adjacency matrix, got {self.coupling!r}"
            )
        check.number("p_fail", self.p_fail, 0.0, 1.0)
        check.number("fall_penalty", self.fall_penalty, 0.0, MAX_FALL_PENALTY)
        check.number(
            "clicks_per_stroke", self.clicks_per_stroke, 0.0, MAX_CLICKS_PER_STROKE, low_open=True
        )
        check.number("slip_std", self.slip_std, 0.0, MAX_SLIP_STD)
        check.flag("terminate_on_fall", self.terminate_on_fall)
        if not isinstance(self.faults, dict):
            raise ValueError(f"faults: expected a dict leg -> fault, got {self.faults!r}")
        for leg, fault in self.faults.items():
            if fault not in FAULTS:
                raise ValueError(f"faults: leg {leg!r} has fault {fault!r}; allowed: {FAULTS}")
        if "lifted" in self.faults.values() and self.discretization.first_airborne is None:
            raise ValueError("faults: 'lifted' needs a discretization with an airborne zone")

    @classmethod
    def from_options(cls, options: dict[str, Any]) -> HexapodConfig:
        """Return the configuration of keyword options; an unknown option name is a
        ``ValueError``."""
        names = tuple(f.name for f in fields(cls))
        unknown = sorted(set(options) - set(names))
        if unknown:
            raise ValueError(f"unknown option(s) {unknown}; the options are {list(names)}")
        return cls(**options)

    @property
    def variant(self) -> dict[str, Any]:
        """What a leg's observations and actions mean: the options that a lookup table's entries
        depend on (legs, zones, basis, coupling, obs_type). Envs of equal variants (kinematic or
        physical, whatever their other options) take each other's controllers."""
        zones = self.discretization
        coupling = self.coupling
        if not isinstance(coupling, str):
            coupling = np.asarray(coupling).astype(int).tolist()
        return {
            "n_pairs": int(self.n_pairs),
            "zones": zones.names,
            "feet": list(zones.feet),
            "basis": self.behaviours.name,
            "next_zone": [list(row) for row in self.behaviours.next_zone],
            "coupling": coupling,
            "obs_type": self.obs_type,
        }

    @property
    def discretization(self) -> Discretization:
        """The zones, as a :class:`Discretization`."""
        return self.zones if isinstance(self.zones, Discretization) else DISCRETIZATIONS[self.zones]

    @cached_property
    def behaviours(self) -> Basis:
        """The basis behaviours, as a :class:`Basis` over :attr:`discretization` (resolved once;
        the cache is no field, so equality and pickling are the fields')."""
        return bases.resolve(self.basis, self.discretization)
