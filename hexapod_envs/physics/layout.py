"""Where the robot's quantities sit in MuJoCo's arrays, and what is read from them.

Everything here works on batches of ``n`` robots: their ``qpos [n, nq]``, ``qvel [n, nv]`` and
the kinematics MuJoCo computed from them (``xpos``, ``xmat``, ``geom_xpos``, ``geom_xmat``, each
``[n, ...]``), as numpy arrays, however they were stepped. The belt's top and the ground are at
``z = 0``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, fields

import mujoco
import numpy as np

from hexapod_envs.morphology import Morphology
from hexapod_envs.physics.mjcf import FOOT_HALF_LENGTH, standing_height, torso_half_size
from hexapod_envs.physics.params import PhysicsParams

ABSURD_HEIGHTS = 20.0
"""A torso farther than this many standing heights from the surface has diverged."""
ABSURD_SPEED = 1e3
"""A joint faster than this (m/s or rad/s) has diverged."""
DIVERGENCE_WARNINGS = np.array(
    [
        mujoco.mjtWarning.mjWARN_BADQACC,
        mujoco.mjtWarning.mjWARN_BADQVEL,
        mujoco.mjtWarning.mjWARN_BADQPOS,
        mujoco.mjtWarning.mjWARN_CONTACTFULL,
        mujoco.mjtWarning.mjWARN_CNSTRFULL,
    ],
    dtype=np.intp,
)
"""MuJoCo's warnings that mean a simulation can no longer be trusted (on a bad acceleration it
even resets the simulation by itself): each counts as a divergence."""
TORSO_READING = (
    "height",
    "up_x",
    "up_y",
    "up_z",
    "velocity_x",
    "velocity_y",
    "velocity_z",
    "spin_x",
    "spin_y",
    "spin_z",
)
"""What :meth:`BodyLayout.torso_reading` reads, in order: the torso centre's height above the
surface; the world's up axis in the torso's frame (x forward, y left, z up: ``(0, 0, 1)``
standing level); the torso's velocity relative to the surface (on the treadmill, ``velocity_x``
is minus the belt's speed: the speed the robot walks at) and its angular velocity (about its
own axes; on the treadmill, whose torso only heaves, pitches and rolls: the roll and pitch
joints' rates, ``spin_z`` 0)."""
TORSO_LATERAL = np.array(
    [TORSO_READING.index(n) for n in ("up_y", "velocity_y", "spin_x", "spin_z")]
)
"""The readings that change sign when the robot is mirrored left-right (y to -y)."""


@dataclass
class Kinematics:
    """Live ``[n, ...]`` views of the robots' computed kinematics."""

    xpos: np.ndarray
    xmat: np.ndarray
    geom_xpos: np.ndarray
    geom_xmat: np.ndarray

    @classmethod
    def of(cls, view: Callable[[str], np.ndarray]) -> Kinematics:
        """Return the kinematics whose every field is ``view(its name)``."""
        return cls(*(view(field.name) for field in fields(cls)))

    def rows(self, rows) -> Kinematics:
        """Return the kinematics of the robots ``rows`` (an index array or a slice)."""
        return Kinematics.of(lambda name: getattr(self, name)[rows])


class BodyLayout:
    """The addresses of a compiled robot's joints, actuators, bodies and geoms, and the readings
    of its state.

    Attributes:
        leg_qpos: ``[n_legs, 2]`` qpos addresses of each leg's (swing, lift) hinges.
        leg_actuators: ``[n_legs, 2]`` the indices of their servos in ``ctrl``.
        servo_act: ``[n_legs, 2]`` each servo's address in ``act`` (its filtered target), or -1
            for a servo without a filter.
        stand: the torso's standing height.
    """

    def __init__(self, mj_model: mujoco.MjModel, morphology: Morphology, params: PhysicsParams):
        self.params = params
        names = morphology.names
        hinge = ("swing", "lift")
        self.leg_qpos = np.array(
            [[mj_model.joint(f"{leg}_{h}").qposadr[0] for h in hinge] for leg in names]
        )
        self.leg_actuators = np.array(
            [[mj_model.actuator(f"{leg}_{h}").id for h in hinge] for leg in names]
        )
        self.leg_dof = np.array(
            [[mj_model.joint(f"{leg}_{h}").dofadr[0] for h in hinge] for leg in names]
        )
        self.servo_act = mj_model.actuator_actadr[self.leg_actuators]
        self.servo_range = mj_model.actuator_ctrlrange[self.leg_actuators[0]].copy()
        self.stand = standing_height(params)
        self.half_size = np.array(torso_half_size(morphology, params))
        self.torso = mj_model.body("torso").id
        self.feet = np.array([mj_model.geom(f"{leg}_foot").id for leg in names])
        self.foot_half_length = FOOT_HALF_LENGTH * params.foot_radius
        if params.rig == "treadmill":
            self.odometer_qpos, self.odometer_sign = mj_model.joint("belt").qposadr[0], -1.0
            dof = {
                name: mj_model.joint(name).dofadr[0] for name in ("belt", "heave", "roll", "pitch")
            }
            # velocity x, y, z, spin x, y, z as signed dofs (a weight of 0: none)
            self._torso_dof = np.array([dof["belt"], 0, dof["heave"], dof["roll"], dof["pitch"], 0])
            self._torso_weight = np.array([-1.0, 0.0, 1.0, 1.0, 1.0, 0.0])
        else:
            self.odometer_qpos, self.odometer_sign = mj_model.joint("root").qposadr[0], 1.0
            self._torso_dof = mj_model.joint("root").dofadr[0] + np.arange(6)
            self._torso_weight = np.ones(6)

    def leg_angles(self, qpos: np.ndarray) -> np.ndarray:
        """Return ``[n, n_legs, 2]`` each leg's (swing, lift) angles."""
        return qpos[:, self.leg_qpos]

    def leg_velocities(self, qvel: np.ndarray) -> np.ndarray:
        """Return ``[n, n_legs, 2]`` each leg's (swing, lift) angular velocities."""
        return qvel[:, self.leg_dof]

    def torso_reading(self, qvel: np.ndarray, kin: Kinematics) -> np.ndarray:
        """Return ``[n, len(TORSO_READING)]`` the torso's height, attitude and velocities
        (:data:`TORSO_READING`)."""
        height = kin.xpos[:, self.torso, 2:3]
        up = kin.xmat[:, self.torso, 6:9]  # the z components of the torso's axes
        return np.concatenate([height, up, qvel[:, self._torso_dof] * self._torso_weight], axis=1)

    def position(self, qpos: np.ndarray) -> np.ndarray:
        """Return ``[n]`` the odometer's position in metres (forward positive): minus the belt's, or
        the torso's x on the ground."""
        return self.odometer_sign * qpos[:, self.odometer_qpos]

    def fallen(self, kin: Kinematics, lifted: np.ndarray) -> np.ndarray:
        """Return ``[n]`` bool: the robot is down. Its torso's centre is below ``fall_height`` of
        its standing height, or the torso touches the surface (its lowest corner within
        ``touch_margin`` of it), or so does a foot that its servo holds lifted (``lifted [n,
        n_legs]``: the robot leans on a leg meant to be in the air), or the torso tilts past
        ``fall_tilt``."""
        p = self.params
        height = kin.xpos[:, self.torso, 2]
        up = kin.xmat[:, self.torso, 6:9]  # the z components of the torso's axes
        lowest = height - np.abs(up) @ self.half_size
        # a capsule's lowest point: its centre less the radius and its axis' vertical half span
        axis_z = np.abs(kin.geom_xmat[:, self.feet, 8])
        foot = kin.geom_xpos[:, self.feet, 2] - p.foot_radius - self.foot_half_length * axis_z
        return (
            (height < p.fall_height * self.stand)
            | (np.minimum(lowest, np.where(lifted, foot, np.inf).min(axis=1)) < p.touch_margin)
            | (up[:, 2] < math.cos(p.fall_tilt))
        )

    def divergence(self, qpos: np.ndarray, qvel: np.ndarray, kin: Kinematics) -> np.ndarray:
        """Return ``[n]`` bool: the state is not physical (NaN, the torso absurdly far from the
        surface, a joint absurdly fast); :meth:`why` says which."""
        sane = (np.abs(qvel).max(axis=1) < ABSURD_SPEED) & np.isfinite(qpos).all(axis=1)
        return ~(sane & (np.abs(kin.xpos[:, self.torso, 2]) < ABSURD_HEIGHTS * self.stand))

    def why(self, qpos: np.ndarray, qvel: np.ndarray) -> str:
        """What :meth:`divergence` found wrong with one robot's ``qpos [nq]``, ``qvel [nv]``."""
        if not (np.isfinite(qpos).all() and np.isfinite(qvel).all()):
            return "NaN or infinity in the state"
        if np.abs(qvel).max() >= ABSURD_SPEED:
            return f"a joint faster than {ABSURD_SPEED:g} (m/s or rad/s)"
        return f"the torso more than {ABSURD_HEIGHTS:g} standing heights from the surface"
