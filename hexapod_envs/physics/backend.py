"""The MuJoCo body as an env backend (:mod:`hexapod_envs.backend`): :data:`PHYSICS`.

An env of this backend takes two kinds of keyword options, told apart by their names: the robot's
(:data:`ROBOT_OPTIONS`, the :class:`~hexapod_envs.config.HexapodConfig` fields that mean here
what they mean on the kinematic model) and the body's (:data:`BODY_OPTIONS`, the
:class:`~hexapod_envs.physics.params.PhysicsParams` fields). Options that mean nothing for the
body (:data:`REFUSED`) are refused, saying why; any other name is a ValueError listing both kinds.
Its ``rgb_array`` pictures come from MuJoCo's renderer.
"""

from __future__ import annotations

from dataclasses import fields
from typing import Any

import numpy as np

from hexapod_envs.backend import Backend
from hexapod_envs.config import HexapodConfig
from hexapod_envs.model import HexapodModel
from hexapod_envs.physics.params import PhysicsParams
from hexapod_envs.physics.render import PhysicsRenderer
from hexapod_envs.physics.robots import SLIP_REFUSED, PhysicsRobotBatch

REFUSED = {"slip_std": SLIP_REFUSED}
"""The kinematic model's options that mean nothing for the body -> why. (``odometer="integer"``
stays: it is the reading of an encoder on the belt, as on the real treadmill.)"""
ROBOT_OPTIONS = tuple(f.name for f in fields(HexapodConfig) if f.name not in REFUSED)
"""The options of the robot, its zones, basis, observations and rewards, as on the kinematic
model."""
BODY_OPTIONS = tuple(f.name for f in fields(PhysicsParams))
"""The physical parameters."""


def split_options(options: dict[str, Any]) -> tuple[dict[str, Any], dict[str, Any]]:
    """Return ``(robot options, body options)`` of an env's keyword options; a name in neither is a
    ValueError listing both kinds."""
    unknown = sorted(set(options) - set(ROBOT_OPTIONS) - set(BODY_OPTIONS))
    if unknown:
        raise ValueError(
            f"unknown option(s) {unknown}; the options are the robot's {list(ROBOT_OPTIONS)} and "
            f"the body's (physical parameters) {list(BODY_OPTIONS)}"
        )
    robot = {name: value for name, value in options.items() if name in ROBOT_OPTIONS}
    body = {name: value for name, value in options.items() if name in BODY_OPTIONS}
    return robot, body


def physics_robots(options: dict[str, Any], n: int) -> PhysicsRobotBatch:
    """Return ``n`` simulated robots for an env's keyword options (validated: :func:`split_options`,
    then :class:`HexapodConfig` and :class:`PhysicsParams`)."""
    robot, body = split_options(options)
    return PhysicsRobotBatch(HexapodModel(HexapodConfig(**robot)), n, PhysicsParams(**body))


class BodyPicture:
    """Robot 0 as MuJoCo renders it (a :data:`hexapod_envs.backend.Picture`: the simulation's own
    state is drawn, so the zones, odometer and fall given are not needed); ``close()`` frees the
    renderer's GL context. Made at an env's first ``rgb_array`` render: where no GL context can
    be made, that render raises the ``RuntimeError`` that names ``MUJOCO_GL``
    (:class:`PhysicsRenderer`)."""

    def __init__(self, robots: PhysicsRobotBatch) -> None:
        self._renderer = PhysicsRenderer(robots)

    def __call__(self, zones: np.ndarray, odometer: float, fallen: bool) -> np.ndarray:
        return self._renderer.frame(0)

    def close(self) -> None:
        self._renderer.close()


PHYSICS = Backend("physics", physics_robots, BodyPicture, refused=REFUSED)
"""The MuJoCo body: :class:`PhysicsRobotBatch` robots, drawn by MuJoCo's renderer."""
