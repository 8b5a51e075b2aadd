"""N robots in MuJoCo, stepped in place: the physics backend with :class:`RobotBatch`'s interface.

Same names, same meanings: ``state`` is the joint state (mixed radix, L1 first) of the zones
*measured* after each step, ``zones`` the zones (a fresh array), ``odometer`` the clicks walked
this episode,
``steps`` the steps since reset; ``reset``, ``step``, ``step_joint``, ``step_one`` and
``observe_index`` take and return what :class:`hexapod_envs.simulator.RobotBatch`'s do, so an
environment adapter steps either backend unchanged.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from hexapod_envs import validation as check
from hexapod_envs.model import HexapodModel
from hexapod_envs.physics.engine import Simulation
from hexapod_envs.physics.params import PhysicsParams
from hexapod_envs.physics.postures import LIFT, Postures
from hexapod_envs.simulator import (
    FailureSampler,
    Generators,
    StepOutcome,
    draw_each,
    observe_states,
    odometer_reward,
    random_zones,
)

SLIP_REFUSED = (
    "the feet slip on the belt by themselves here, through friction and the belt's inertia, so "
    "the kinematic model's stand-in for slip, a Gaussian factor on the distance, would count "
    "slip twice"
)
"""Why the body takes no ``slip_std``."""


class PhysicsRobotBatch:
    """Simulate ``n`` robots of one model in MuJoCo on their rigs (treadmill or ground).

    A decision step: each leg's basis behaviour (the model's, after any ``p_fail`` failure, which
    makes the leg stay) picks its target zone; the servos drive every leg to its target posture
    (phased: see :class:`Postures`) for the decision period; then each leg's zone is measured as
    the posture nearest its joint angles. A leg that could not reach its target (blocked, dragged,
    knocked) is seen where it is. The reward is the odometer's advance in clicks,
    ``clicks_per_stroke`` for a foot's stroke (front posture to back) of travel, less
    ``fall_penalty * clicks_per_stroke`` on a fall (see :meth:`BodyLayout.fallen`, checked at the
    phase switch and at the end of the step); ``odometer="integer"`` acts on top as in
    :class:`RobotBatch`. A fall ends nothing here. ``slip_std`` is refused (:data:`SLIP_REFUSED`).

    Args:
        model: the configuration (zones, basis, faults, ``p_fail``, rewards, ``init``) and
            morphology.
        n: robots.
        params: the physical parameters (the defaults of :class:`PhysicsParams` if None).
        n_threads: threads the robots are stepped on; None:
            :func:`~hexapod_envs.physics.engine.default_threads` (one per core, at most ``n`` and
            ``OMP_NUM_THREADS``).

    Raises:
        ValueError: a bad ``n``, ``n_threads`` or ``params``, or a ``slip_std`` other than 0.
        PhysicsDivergence: when a simulation diverges (NaN, absurd positions or speeds, a MuJoCo
            warning), naming the robot and its step; the robots' state is then undefined.
    """

    def __init__(
        self,
        model: HexapodModel,
        n: int,
        params: PhysicsParams | None = None,
        *,
        n_threads: int | None = None,
    ) -> None:
        if model.config.slip_std != 0:
            raise ValueError(f"slip_std: the body takes none ({SLIP_REFUSED}); leave it at 0")
        self.model = model
        self.n = check.integer("n", n, 1)
        check.optional_integer("n_threads", n_threads, 1)
        if params is not None and not isinstance(params, PhysicsParams):
            raise ValueError(f"params: expected None or a PhysicsParams, got {params!r}")
        self.params = PhysicsParams() if params is None else params
        self.postures = Postures(model.discretization, self.params)
        self.simulation = Simulation(model.morphology, self.params, self.n, n_threads)
        self.layout = self.simulation.layout
        self.state = np.zeros(self.n, dtype=np.int64)
        self.odometer = np.zeros(self.n)
        self.steps = np.zeros(self.n, dtype=np.int64)
        p_fail = model.config.p_fail
        self.failures = FailureSampler(model.n_legs, p_fail) if p_fail > 0 else None
        self.clicks_per_metre = model.config.clicks_per_stroke / self.postures.stroke_metres

    @property
    def zones(self) -> np.ndarray:
        """Return ``[n, n_legs]`` the zones measured after the last reset or step (decoded from
        the joint states: a fresh array)."""
        return self.model.decode_state(self.state)

    def draws_random(self, init=None) -> bool:
        """Return whether :meth:`reset` with ``init`` or a step draws random numbers (a random
        start, reset noise, action failures)."""
        noisy = self.params.reset_noise_scale > 0
        return self.model.start(init) is None or noisy or self.failures is not None

    def observe_index(self) -> np.ndarray:
        """Return ``[n, n_legs]`` each leg's observation as one mixed-radix index (self first)."""
        return observe_states(self.model, self.state)

    def reset(self, rng: Generators, init=None, mask: np.ndarray | None = None) -> None:
        """Reset the robots in ``mask`` (all by default) to ``init`` (the model's by default).

        The legs start at the initial zones' postures (plus ``reset_noise_scale`` noise), the body
        settles, and the zones are then measured.

        Args:
            rng: the generators of a random start and of the reset noise (:data:`Generators`).
            init: as :meth:`RobotBatch.reset`'s, or an ``[k, n_legs]`` array of zones, a start
                for each of the ``k`` robots reset.
            mask: ``[n]`` bool, the robots to reset; None: all.
        """
        model = self.model
        ids = np.arange(self.n) if mask is None else np.flatnonzero(mask)
        if isinstance(init, np.ndarray) and init.ndim == 2:
            starts = check.index_array("init", init, (ids.size, model.n_legs), model.n_zones)
            start = model.hold_lifted(starts.copy())
        else:
            start = model.start(init)
        if start is None:
            zones = random_zones(model, rng, ids.size)
        else:
            zones = np.broadcast_to(start, (ids.size, model.n_legs))
        angles = self.postures.table[zones]
        noise = self.params.reset_noise_scale
        if noise > 0:
            angles = angles + draw_each(
                rng, ids.size, lambda g, k: g.uniform(-noise, noise, (k, *angles.shape[1:]))
            )
        self.simulation.reset(ids, angles)
        qpos = self.simulation.qpos[ids]
        self.state[ids] = model.encode_state(
            self.postures.measure(self.layout.leg_angles(qpos), zones)
        )
        self.odometer[ids] = 0.0
        self.steps[ids] = 0

    def step(
        self,
        actions: np.ndarray,
        rng: Generators,
        *,
        on_frame: Callable[[], None] | None = None,
        frames: int = 1,
    ) -> StepOutcome:
        """Step every robot with valid per-leg ``actions [n, n_legs]``; ``state`` and ``odometer``
        become new arrays.

        Args:
            actions: every leg's basis behaviour, integers in ``[0, n_actions)`` (not checked).
            rng: the generators of the action failures (:data:`Generators`).
            on_frame: if given, called ``frames`` times during the step, at equal intervals of
                simulated time (the last at its end), to render it.
            frames: how many times ``on_frame`` is called.

        Returns:
            Every robot's reward, clicks walked and fall.
        """
        return self._advance(actions, rng, on_frame, frames)

    def step_joint(
        self,
        joint_actions: np.ndarray,
        rng: Generators,
        *,
        on_frame: Callable[[], None] | None = None,
        frames: int = 1,
    ) -> StepOutcome:
        """Step every robot with valid joint action indices ``[n]`` (the centralized view);
        ``on_frame`` and ``frames`` as in :meth:`step`."""
        return self._advance(self.model.decode_action(joint_actions), rng, on_frame, frames)

    def step_one(self, joint_action: int, rng: Generators) -> tuple[float, float, bool]:
        """Step a batch of one robot with a joint action (the same draws and physics as
        :meth:`step_joint`).

        Returns:
            ``(reward, clicks, fallen)`` as Python scalars.
        """
        outcome = self.step_joint(np.array([joint_action], dtype=np.int64), rng)
        return float(outcome.reward[0]), float(outcome.clicks[0]), bool(outcome.fallen[0])

    def hold_targets(self, targets: np.ndarray, nstep: int) -> StepOutcome:
        """Hold every robot's servo targets ``targets [n, n_legs, 2]`` (radians, swing and lift;
        within the servos' ``ctrlrange``) for ``nstep`` substeps: the continuous control path.

        The reward is the odometer's advance in clicks, less the share ``nstep / frame_skip`` of
        the fall penalty on a fall (:meth:`BodyLayout.fallen` at the end, a foot counting as held
        lifted when its lift target is above half ``lift_angle``), so that walking and falling
        cost the same per simulated second as on the discrete face. ``state`` becomes the zones
        measured from the joint angles (the posture nearest each leg), for the gait diagram."""
        sim, zones = self.simulation, self.zones
        before = self.layout.position(sim.qpos)
        sim.hold(targets, nstep, self.steps)
        lifted = targets[..., LIFT] > self.params.lift_angle / 2
        fallen = self.layout.fallen(sim.kinematics, lifted)
        clicks = (self.layout.position(sim.qpos) - before) * self.clicks_per_metre
        sim.recentre_belt()
        measured = self.postures.measure(self.layout.leg_angles(sim.qpos), zones)
        self.state = self.model.encode_state(measured)
        share = nstep / self.params.frame_skip
        self.odometer, reward = odometer_reward(self.model, self.odometer, clicks, fallen, share)
        self.steps += 1
        return StepOutcome(reward=reward, clicks=clicks, fallen=fallen)

    def _advance(self, actions, rng, on_frame, frames) -> StepOutcome:
        model, sim = self.model, self.simulation
        zones = self.zones
        fail = (
            None if self.failures is None else self.failures.bits(self.failures.draw(rng, self.n))
        )
        target = model.next_zones(zones, actions, fail)  # the basis behaviours
        before = self.layout.position(sim.qpos)
        fallen = sim.decide(self.postures.targets(zones, target), self.steps, on_frame, frames)
        clicks = (self.layout.position(sim.qpos) - before) * self.clicks_per_metre
        sim.recentre_belt()
        self.state = model.encode_state(
            self.postures.measure(self.layout.leg_angles(sim.qpos), target)
        )
        self.odometer, reward = odometer_reward(model, self.odometer, clicks, fallen)
        self.steps += 1
        return StepOutcome(reward=reward, clicks=clicks, fallen=fallen)
