"""Many copies of the compiled robot, stepped together on threads: the physics of a decision step.

The simulations are :class:`mujoco.batch.Batch` rows (one state vector per robot, stepped by
MuJoCo's own C threads, bit-identical to one ``MjData`` per robot at any thread count), with no
Python loop over robots; it needs mujoco >= 4.1 (why this engine: docs/design.md §8).

Unless told how many, robots step on :func:`default_threads`: one thread per core, at most one per
robot, and at most ``OMP_NUM_THREADS`` where that is set, the usual per-process cap on a library's
threads. A process pool's workers set it to 1 (``benchmarks/sweep/executors.py``), so that physics
jobs in every worker at once ask for no more threads than there are cores.
"""

from __future__ import annotations

import os
import warnings
from collections.abc import Callable, Iterator
from contextlib import contextmanager

import mujoco
import mujoco.batch
import numpy as np

from hexapod_envs.morphology import Morphology
from hexapod_envs.physics.layout import DIVERGENCE_WARNINGS, BodyLayout, Kinematics
from hexapod_envs.physics.mjcf import build_mjcf
from hexapod_envs.physics.params import PhysicsParams
from hexapod_envs.physics.postures import LIFT

WARNING_COUNT = 1
"""Column of ``Batch.warning`` that counts a warning's occurrences (column 0 is its last info)."""
CHUNK = 1000
"""Substeps stepped in one call to MuJoCo (some 15 ms a robot): Ctrl-C is handled between them."""


@contextmanager
def _mujoco_warnings() -> Iterator[list[str]]:
    """Hold MuJoCo's own warnings (which it prints and appends to ``MUJOCO_LOG.TXT``) in the
    list yielded, while the block runs: the simulation reports them itself."""
    held: list[str] = []
    previous = mujoco.get_mju_user_warning()
    mujoco.set_mju_user_warning(held.append)
    try:
        yield held
    finally:
        mujoco.set_mju_user_warning(previous)


def default_threads(n: int) -> int:
    """Return the threads ``n`` robots step on when none are asked for: ``min(n, cores,
    OMP_NUM_THREADS)``, the last where it is set to a positive integer (the first of a
    comma-separated list: OpenMP's threads of the outermost level)."""
    cores = os.cpu_count() or 1
    cap = os.environ.get("OMP_NUM_THREADS", "").split(",")[0].strip()
    if cap.isdigit() and int(cap) > 0:
        cores = min(cores, int(cap))
    return min(n, cores)


class PhysicsDivergence(RuntimeError):
    """The simulation left the physical: NaN, absurd positions or speeds, or a MuJoCo warning."""


class Simulation:
    """``n`` robots of one morphology and parameter set, in MuJoCo.

    Attributes:
        mj_model: the compiled model (shared by every robot).
        layout: where the robot's quantities sit in its state.
        qpos, qvel, ctrl, act: live ``[n, ...]`` views of every robot's state; a write is the
            robot's state at its next step.

    The robots step on ``n_threads`` threads (:func:`default_threads` if None).
    """

    def __init__(
        self, morphology: Morphology, params: PhysicsParams, n: int, n_threads: int | None = None
    ):
        self.morphology = morphology
        self.params = params
        self.n = n
        self.mj_model = mujoco.MjModel.from_xml_string(build_mjcf(morphology, params))
        self.layout = BodyLayout(self.mj_model, morphology, params)
        threads = default_threads(n) if n_threads is None else n_threads
        self.batch = mujoco.batch.Batch(self.mj_model, n, nthread=threads)
        self.qpos = self.batch.bind("qpos")
        self.qvel = self.batch.bind("qvel")
        self.ctrl = self.batch.bind("ctrl")
        self.act = self.batch.bind("act")
        self.kinematics = Kinematics.of(self.batch.bind)
        self._settle_steps = params.settle_substeps
        self._first_steps = round(params.phase_delay * params.frame_skip)
        filtered = self.layout.servo_act >= 0  # the servos with a target filter
        self._filtered = filtered
        self._filter_act = self.layout.servo_act[filtered]

    def __getstate__(self) -> dict:
        """What a copy (``copy.deepcopy``, ``pickle``) keeps: what the simulation is made of and
        every robot's state (MuJoCo's own objects are made anew from them)."""
        return {
            "morphology": self.morphology,
            "params": self.params,
            "n": self.n,
            "n_threads": self.batch.nthread,
            "state": self.batch.state.copy(),
            "warning": self.batch.warning.copy(),
        }

    def __setstate__(self, saved: dict) -> None:
        """Rebuild the simulation :meth:`__getstate__` describes, its robots where they were."""
        self.__init__(saved["morphology"], saved["params"], saved["n"], saved["n_threads"])
        self.batch.state[...] = saved["state"]
        self.batch.warning[...] = saved["warning"]
        self.batch.forward(None, stage=mujoco.mjtStage.mjSTAGE_POS)

    def reset(self, ids: np.ndarray, leg_angles: np.ndarray) -> None:
        """Reset robots ``ids`` to their rig's rest state with legs at ``leg_angles [k, n_legs,
        2]`` and the servos holding them, then let them settle for ``settle_time``."""
        if ids.size == 0:
            return
        self.batch.reset(ids, stage=mujoco.mjtStage.mjSTAGE_NONE)
        rows = ids[:, None, None]
        self.qpos[rows, self.layout.leg_qpos] = leg_angles
        self.ctrl[rows, self.layout.leg_actuators] = leg_angles
        self.act[ids[:, None], self._filter_act] = leg_angles[:, self._filtered]
        if self._settle_steps:
            self._step(ids, self._settle_steps, "the settling after a reset")

    def decide(
        self,
        servo: np.ndarray,
        when: np.ndarray,
        on_frame: Callable[[], None] | None = None,
        frames: int = 1,
    ) -> np.ndarray:
        """Run one decision step of every robot: servo targets ``servo[:, :, 0]`` (``[n, n_legs,
        2]``) for the first ``phase_delay`` of the period, then ``servo[:, :, 1]``.

        Returns ``[n]`` bool: the robot was down (:meth:`BodyLayout.fallen`) at the phase switch
        or at the end.
        ``when`` (``[n]``, the robots' step counts) names the step in a divergence error.
        ``on_frame()``, if given, is called ``frames`` times, at equal intervals of the period (the
        last at its end), to render it; cutting the period so changes nothing in the physics.
        """
        skip, switch = self.params.frame_skip, self._first_steps
        frame_stops = set()
        if on_frame is not None:
            frame_stops = {round(skip * (k + 1) / frames) for k in range(frames)}
        stops = {switch, skip} | frame_stops
        fallen = np.zeros(self.n, dtype=bool)
        done = 0
        for stop in sorted(stops - {0}):
            self.hold(servo[:, :, int(done >= switch)], stop - done, when)
            done = stop
            if stop in (switch, skip):
                lifted = servo[:, :, int(stop > switch), LIFT] > 0  # airborne postures lift
                fallen |= self.layout.fallen(self.kinematics, lifted)
            if stop in frame_stops:
                on_frame()
        return fallen

    def hold(self, servo: np.ndarray, nstep: int, when: np.ndarray) -> None:
        """Set every robot's servo targets to ``servo [n, n_legs, 2]`` and run ``nstep``
        substeps: the one path by which both faces move the legs (a decision step's phases, a
        continuous control period). ``when`` (``[n]``) names the step in a divergence error."""
        self.ctrl[:, self.layout.leg_actuators] = servo
        self._step(None, nstep, "step", when)

    def recentre_belt(self) -> None:
        """Move every belt back by whole metres to within a metre of its start: the belt is
        uniform (``BELT_HALF_LENGTH`` long each way, its texture a whole number of tiles a metre),
        so neither its contact with the feet nor its picture changes, and it never runs out."""
        if self.params.rig == "treadmill":
            belt = self.qpos[:, self.layout.odometer_qpos]
            belt -= np.trunc(belt)

    def _step(self, ids, nstep: int, what: str, when: np.ndarray | None = None) -> None:
        """Step robots ``ids`` (None: all) ``nstep`` substeps, :data:`CHUNK` at a time (so that
        Ctrl-C stops a long simulation: Python handles signals between chunks); MuJoCo's own
        warnings are held, and raised as a :class:`PhysicsDivergence` naming them or, where
        they are not divergence, issued as Python warnings."""
        with _mujoco_warnings() as held:
            for done in range(0, nstep, CHUNK):
                self.batch.step(
                    ids, nstep=min(CHUNK, nstep - done), stage=mujoco.mjtStage.mjSTAGE_POS
                )
                self._check(ids, what, when)
        for message in dict.fromkeys(held):
            warnings.warn(f"MuJoCo: {message}", RuntimeWarning, stacklevel=3)

    def _check(self, ids, what: str, when: np.ndarray | None) -> None:
        rows = slice(None) if ids is None else ids
        counts = self.batch.warning[rows][:, DIVERGENCE_WARNINGS, WARNING_COUNT]
        kin = self.kinematics.rows(rows)
        bad = counts.any(axis=1) | self.layout.divergence(self.qpos[rows], self.qvel[rows], kin)
        if bad.any():
            i = int(np.argmax(bad))
            robot = i if ids is None else int(ids[i])
            if counts[i].any():
                warning = mujoco.mjtWarning(DIVERGENCE_WARNINGS[np.argmax(counts[i] > 0)])
                why = f"MuJoCo warning {warning.name}"
            else:
                why = self.layout.why(self.qpos[robot], self.qvel[robot])
            step = "" if when is None else f" {int(when[robot]) + 1}"
            raise PhysicsDivergence(
                f"the simulation of robot {robot} diverged in {what}{step}: {why}; try more "
                "damping, softer servo gains or a shorter timestep"
            )

    def data(self, i: int, data: mujoco.MjData | None = None) -> mujoco.MjData:
        """Robot ``i``'s state in ``data`` (a new ``MjData`` if None), its kinematics computed
        (for rendering)."""
        data = self.batch.get_data(i, data)
        mujoco.mj_forward(self.mj_model, data)
        return data
