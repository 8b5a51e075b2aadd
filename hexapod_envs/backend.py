"""The seam between the environment APIs and the robots they step.

Every env (parallel, AEC, central, vector, batch) takes its robots from the :class:`Backend` in its
class attribute ``backend``; :data:`KINEMATIC`, the treadmill model, is the default. A second body
(the MuJoCo physics: ``hexapod_envs.physics.backend.PHYSICS``) is one more ``Backend`` whose robots
have :class:`Robots`' interface, and its envs are the same classes with that backend::

    class PhysicsParallelEnv(HexapodParallelEnv):
        backend = PHYSICS

Spaces and observations come from the robots' ``model`` (a :class:`HexapodModel`), so a controller
or a learner moves between backends unchanged.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from hexapod_envs import validation as check
from hexapod_envs.config import HexapodConfig
from hexapod_envs.model import HexapodModel
from hexapod_envs.rendering import TopView
from hexapod_envs.simulator import Generators, RobotBatch, StepOutcome

RESET_OPTIONS = ("init",)
"""The keys of ``reset(options=...)`` in every env: what :meth:`Robots.reset` takes."""

Picture = Callable[[np.ndarray, float, bool], np.ndarray]
"""Draws robot 0 as an ``[H, W, 3]`` uint8 image, given its joint zones, odometer and whether its
last step fell. A picture with a ``close()`` method is closed when its env is."""


class Robots(Protocol):
    """Step ``n`` robots together: what an env needs of a backend (:class:`RobotBatch`'s
    interface).

    Arrays are over the robots: ``reset`` writes into them, a step may replace them by
    new arrays (read them from the robots after each call rather than keep them); all
    randomness comes from the generators passed in: one for the batch, or one per robot
    (:data:`~hexapod_envs.simulator.Generators`), each robot then drawing what a batch of one would
    from its own."""

    model: HexapodModel
    """The options every backend shares, the zones, the basis and the observations (spaces)."""
    n: int
    state: np.ndarray
    """``[n]`` int64: the joint state (zones in mixed radix, ``L1`` most significant)."""
    odometer: np.ndarray
    """``[n]`` float64: clicks walked since the robot's reset (distance only)."""
    steps: np.ndarray
    """``[n]`` int64: steps since the robot's reset."""

    @property
    def zones(self) -> np.ndarray:
        """Return ``[n, n_legs]`` the zone of every leg."""
        ...

    def draws_random(self, init=None) -> bool:
        """Return whether ``reset(rng, init)`` or a step draws random numbers."""
        ...

    def reset(self, rng: Generators, init=None, mask: np.ndarray | None = None) -> None:
        """Reset the robots in ``mask`` (all by default) to ``init`` (anything
        :meth:`HexapodModel.parse_init` takes; the configured one by default)."""
        ...

    def step(self, actions: np.ndarray, rng: Generators) -> StepOutcome:
        """Step every robot with valid per-leg actions ``[n, n_legs]``."""
        ...

    def step_joint(self, joint_actions: np.ndarray, rng: Generators) -> StepOutcome:
        """Step every robot with valid joint actions ``[n]``."""
        ...

    def step_one(self, joint_action: int, rng: np.random.Generator) -> tuple[float, float, bool]:
        """Step a batch of one with a joint action; return ``(reward, clicks, fallen)``, as
        ``step_joint`` would give them."""
        ...

    def observe_index(self) -> np.ndarray:
        """Return ``[n, n_legs]`` every leg's observation as one index
        (``HexapodModel.observe_index`` of the zones)."""
        ...


@dataclass(frozen=True)
class Backend:
    """Tell an env how to make and draw its robots.

    Args:
        name: the backend's name, for messages.
        make_robots: ``make_robots(options, n)``: ``n`` robots for the env's keyword options
            (validated there: a bad or unknown option is a ValueError naming it).
        picture: ``picture(robots)``: the function that draws robot 0 (made at the first
            ``rgb_array`` render).
        refused: option name -> why it means nothing for this backend; giving one is a
            ValueError that says so.
    """

    name: str
    make_robots: Callable[[dict[str, Any], int], Robots]
    picture: Callable[[Robots], Picture]
    refused: Mapping[str, str] = field(default_factory=dict)

    def robots(self, options: Mapping[str, Any], n: int) -> Robots:
        """Make ``n`` robots for ``options``.

        Raises:
            ValueError: an option that means nothing for this backend (saying why), or one that
                ``make_robots`` refuses.
        """
        for option in options:
            if option in self.refused:
                raise ValueError(
                    f"{option}: means nothing for the {self.name} robots ({self.refused[option]}); "
                    "leave it out"
                )
        return self.make_robots(dict(options), n)


def reset_init(
    options: Any, model: HexapodModel, name: str = "options", warned: set[str] | None = None
) -> Any:
    """Return what :meth:`Robots.reset` takes for ``reset(options=...)``: the one check of reset
    options of every env, made before the env seeds anything.

    Args:
        options: the reset options (None or a dict).
        model: the env's model, which parses ``init``.
        name: the argument's name, for messages.
        warned: an env's record of the unknown keys it has warned about. With it, an unknown key
            is a ``UserWarning`` naming it and the known keys, once per key for that record (the
            checkers probe ``reset(options={"options": 1})``: docs/design.md §4); without it, a
            ValueError.

    Returns:
        None (no ``init``: the configured start), ``"random"`` or the initial zones.

    Raises:
        ValueError: options that are not a dict, an unknown key without ``warned``, or a bad
            ``init`` (named ``options['init']``, with ``name`` for ``options``).
    """
    if warned is not None and isinstance(options, Mapping):
        unknown = sorted(set(options) - set(RESET_OPTIONS) - warned, key=str)
        if unknown:
            warnings.warn(
                f"{name}: unknown key(s) {unknown} ignored; the keys are {list(RESET_OPTIONS)}",
                stacklevel=3,
            )
            warned.update(unknown)
        options = {key: value for key, value in options.items() if key in RESET_OPTIONS}
    options = check.keys(name, options, RESET_OPTIONS)
    if "init" not in options:
        return None
    start = model.parse_init(options["init"], f"{name}['init']")
    return "random" if start is None else start


def _kinematic_robots(options: dict[str, Any], n: int) -> RobotBatch:
    return RobotBatch(HexapodModel(HexapodConfig.from_options(options)), n)


def _top_view(robots: Robots) -> Picture:
    return TopView(robots.model).draw


KINEMATIC = Backend("kinematic", _kinematic_robots, _top_view)
"""The treadmill model: :class:`RobotBatch` over :class:`HexapodModel`, drawn from above."""
