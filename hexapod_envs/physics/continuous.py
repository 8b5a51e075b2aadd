"""The continuous face of the MuJoCo body: each leg's action is its joints' servo targets.

The robot, its MJCF, parameters, servos, rigs, falls and odometer are the discrete face's
(:class:`~hexapod_envs.physics.robots.PhysicsRobotBatch`, stepped through its continuous control
path :meth:`~hexapod_envs.physics.robots.PhysicsRobotBatch.hold_targets`); only what a leg does
and sees differs. :class:`ContinuousBody` is that difference, shared by the PettingZoo face
(:class:`PhysicsContinuousParallelEnv`, its AEC twin through ``parallel_to_aec``) and the
centralized Gymnasium face (:class:`PhysicsContinuousCentralEnv`).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping
from typing import Any, ClassVar

import numpy as np
from gymnasium import spaces

from hexapod_envs import validation as check
from hexapod_envs.backend import Backend
from hexapod_envs.central import HexapodCentralEnv
from hexapod_envs.parallel import LegAgentsEnv
from hexapod_envs.physics.backend import REFUSED, BodyPicture, physics_robots
from hexapod_envs.physics.layout import TORSO_LATERAL, TORSO_READING
from hexapod_envs.physics.params import MAX_DECISION_SUBSTEPS
from hexapod_envs.physics.robots import PhysicsRobotBatch
from hexapod_envs.presets import DISCRETE_ONLY
from hexapod_envs.rendering import EpisodeRenderer
from hexapod_envs.simulator import StepOutcome

CONTINUOUS_REFUSED = {**REFUSED, **DISCRETE_ONLY}
"""The options the continuous face refuses -> why."""
CONTINUOUS = Backend("continuous physics", physics_robots, BodyPicture, refused=CONTINUOUS_REFUSED)
"""The body's robots as the continuous face makes them: :data:`~hexapod_envs.physics.backend.
PHYSICS`'s, refusing the discrete faces' options too."""
OWN = 4
"""A leg's observation starts with its own swing and lift angles, then their velocities."""
TORSO = len(TORSO_READING)
"""Then the torso's readings (:data:`~hexapod_envs.physics.layout.TORSO_READING`)."""


def control_substeps(control_period: float | None, timestep: float, frame_skip: int) -> int:
    """Return the physics substeps of one control period (None: the decision period,
    ``frame_skip``).

    Raises:
        ValueError: ``control_period`` is not a positive multiple of ``timestep``, or is longer
            than a decision step may be (:data:`~hexapod_envs.physics.params.
            MAX_DECISION_SUBSTEPS` substeps).
    """
    if control_period is None:
        return frame_skip
    check.number("control_period", control_period, 0.0, low_open=True)
    substeps = round(control_period / timestep)
    if substeps < 1 or not math.isclose(substeps * timestep, control_period, rel_tol=1e-9):
        raise ValueError(
            f"control_period: expected a positive multiple of timestep ({timestep!r} s), got "
            f"{control_period!r}"
        )
    if substeps > MAX_DECISION_SUBSTEPS:
        raise ValueError(
            f"control_period: expected at most {MAX_DECISION_SUBSTEPS} substeps of timestep "
            f"{timestep!r} ({MAX_DECISION_SUBSTEPS * timestep:g} s), got {control_period!r} "
            f"({substeps} substeps)"
        )
    return substeps


class ContinuousBody:
    """Simulated robots driven by servo targets: the actions' mapping, the observations and the
    state shared by the continuous faces.

    A leg's action ``a`` in ``[-1, 1]`` per hinge (swing, lift) sets its servo's target
    ``low + (a + 1) / 2 * (high - low)`` over the servo's range (:attr:`servo_range`); actions
    outside ``[-1, 1]`` are clipped, NaN is a ValueError.

    Args:
        robots: the robots (:data:`CONTINUOUS`'s; the envs' are a batch of one).
        control_period: seconds each action is held, a multiple of ``timestep``; None: the
            decision period ``frame_skip * timestep``.

    Attributes:
        substeps: physics substeps per control period.
        servo_range: ``[2, 2]``: the (low, high) target of the swing and the lift servos.
        observation_indices: per leg, where its observation's entries come from in a robot's
            :meth:`readings` (its own, the torso's, mirrored for a right leg, its coupled legs').
        width: the widest leg's observation size (the per-leg views of every leg at once pad to
            it: :meth:`leg_observations`).
    """

    def __init__(self, robots: PhysicsRobotBatch, control_period: float | None) -> None:
        self.robots = robots
        self.model = self.robots.model
        params = self.robots.params
        self.substeps = control_substeps(control_period, params.timestep, params.frame_skip)
        self.control_period = self.substeps * params.timestep
        self.servo_range = self.robots.layout.servo_range
        morphology = self.model.morphology
        n_legs = self.model.n_legs
        torso = 4 * n_legs + np.arange(TORSO)
        mirrored = torso.copy()
        mirrored[TORSO_LATERAL] += TORSO  # the negated copy in the readings
        self.observation_indices = [
            np.concatenate(
                [
                    2 * i + np.arange(2),
                    2 * n_legs + 2 * i + np.arange(2),
                    mirrored if morphology.side[i] else torso,
                    (2 * neighbours[1:, None] + np.arange(2)).ravel(),
                ]
            )
            for i, neighbours in enumerate(self.model.neighbours)
        ]
        self.state_size = 4 * n_legs + TORSO
        self.width = max(index.size for index in self.observation_indices)
        padding = 4 * n_legs + 2 * TORSO  # the zero appended to the readings
        self._padded_indices = np.stack(
            [
                np.concatenate([index, np.full(self.width - index.size, padding)])
                for index in self.observation_indices
            ]
        )

    def observation_space(self, leg: int) -> spaces.Box:
        """Leg ``leg``'s observation space (float32, unbounded)."""
        size = self.observation_indices[leg].size
        return spaces.Box(-np.inf, np.inf, shape=(size,), dtype=np.float32)

    def state_space(self) -> spaces.Box:
        """Return the space of :meth:`state` (float32, unbounded)."""
        return spaces.Box(-np.inf, np.inf, shape=(self.state_size,), dtype=np.float32)

    def targets(self, actions: np.ndarray) -> np.ndarray:
        """Return ``[..., n_legs, 2]`` servo targets (radians) of actions ``[..., n_legs, 2]``
        (clipped to ``[-1, 1]``)."""
        low, high = self.servo_range[:, 0], self.servo_range[:, 1]
        return low + (np.clip(actions, -1.0, 1.0) + 1.0) / 2.0 * (high - low)

    def actions(self, targets: np.ndarray) -> np.ndarray:
        """Return the actions ``[..., n_legs, 2]`` whose servo targets are ``targets`` (the inverse
        of :meth:`targets` within the servos' range)."""
        low, high = self.servo_range[:, 0], self.servo_range[:, 1]
        return 2.0 * (targets - low) / (high - low) - 1.0

    def step(self, actions: np.ndarray) -> StepOutcome:
        """Hold the servo targets of actions ``[n_legs, 2]`` (one robot) or ``[n, n_legs, 2]``
        (every robot of the batch) for a control period."""
        if not np.isfinite(actions).all():
            raise ValueError(f"actions: expected finite numbers in [-1, 1], got {actions!r}")
        targets = self.targets(actions).reshape(self.robots.n, self.model.n_legs, 2)
        return self.robots.hold_targets(targets, self.substeps)

    def readings(self) -> np.ndarray:
        """float64 ``[n, 4 * n_legs + 2 * TORSO]``: per robot, every leg's (swing, lift) angles,
        then their velocities, then the torso's readings, then those readings mirrored (the
        lateral ones negated)."""
        sim, layout = self.robots.simulation, self.robots.layout
        torso = layout.torso_reading(sim.qvel, sim.kinematics)
        mirrored = torso.copy()
        mirrored[:, TORSO_LATERAL] *= -1.0
        n = self.robots.n
        return np.concatenate(
            [
                layout.leg_angles(sim.qpos).reshape(n, -1),
                layout.leg_velocities(sim.qvel).reshape(n, -1),
                torso,
                mirrored,
            ],
            axis=1,
        )

    def observations(self) -> list[np.ndarray]:
        """Return every leg's observation of the first robot (fresh float32 arrays, agent order)."""
        readings = self.readings()[0]
        return [readings[index].astype(np.float32) for index in self.observation_indices]

    def leg_observations(self) -> np.ndarray:
        """float32 ``[n, n_legs, width]``: every robot's legs' observations, each padded with
        zeros to :attr:`width`."""
        readings = self.readings()
        padded = np.concatenate([readings, np.zeros((len(readings), 1))], axis=1)
        return padded[:, self._padded_indices].astype(np.float32)

    def states(self) -> np.ndarray:
        """Return float32 ``[n, state_size]``: per robot, every joint's angle, every joint's
        velocity and the torso's readings."""
        return self.readings()[:, : self.state_size].astype(np.float32)

    def state(self) -> np.ndarray:
        """Return the first robot's row of :meth:`states`."""
        return self.states()[0]


def _leg_actions(agents: list[str], actions: Any) -> np.ndarray:
    """The action dict as ``[n_legs, 2]`` float64; every mistake raises, naming the agent."""
    if not isinstance(actions, Mapping):
        raise ValueError(f"actions: expected a dict agent -> action, got {actions!r}")
    missing = [agent for agent in agents if agent not in actions]
    if missing:
        raise ValueError(f"actions: no action for agent(s) {missing}")
    extra = [agent for agent in actions if agent not in agents]
    if extra:
        raise ValueError(f"actions: unknown agent(s) {extra}; the agents are {agents}")
    rows = []
    for agent in agents:
        row = np.asarray(actions[agent], dtype=np.float64)
        if row.shape != (2,) or not np.isfinite(row).all():
            raise ValueError(
                f"actions[{agent!r}]: expected 2 finite numbers (swing, lift) in [-1, 1], got "
                f"{actions[agent]!r}"
            )
        rows.append(row)
    return np.stack(rows)


class PhysicsContinuousParallelEnv(LegAgentsEnv):
    """Walk the hexapod's MuJoCo body with each leg an agent that sets its joints' servo targets.

    All legs share one reward: how far the odometer advanced (a PettingZoo ``ParallelEnv``; its
    AEC twin is ``parallel_to_aec`` of it, the versioned modules' ``env``).

    ## Description
    The MuJoCo body of :class:`~hexapod_envs.physics.envs.PhysicsParallelEnv` (the same MJCF,
    parameters, servos, rigs and fall rules), driven without zones: each leg's two servos follow
    targets set directly, held for ``control_period`` seconds. The zones are still measured (the
    posture nearest each leg's joint angles) for the gait diagram of ``render_mode="ansi"``. The
    reward is the discrete face's odometer, per control period, so that a gait earns the same
    clicks per simulated second on both faces (docs/design.md §9).

    ## Action Space
    ``Box(-1, 1, (2,), float32)`` per leg: the targets of its swing and lift servos, mapped
    linearly onto the servos' ranges (swing ``[-2, 2] * swing_front``, lift ``[-0.5, lift_angle +
    0.5]`` radians; :class:`ContinuousBody`), held for ``control_period``. Values outside ``[-1,
    1]`` are clipped; NaN, a wrong shape or a missing agent is a ValueError.

    ## Observation Space
    float32 ``Box`` per leg, unbounded: ``[0:2]`` the leg's own swing and lift angles (radians,
    positive forward and up on both sides), ``[2:4]`` their angular velocities, ``[4:14]`` the
    torso's readings (:data:`~hexapod_envs.physics.layout.TORSO_READING`: its height above the
    surface in metres; the world's up axis in the torso's frame, ``(0, 0, 1)`` standing level; its
    velocity relative to the surface, forward positive, and its angular velocity), then the swing
    and lift angles of the legs it is coupled to (``coupling``) in egocentric order
    (contralateral partner, ipsilateral others front to rear, contralateral others front to
    rear), two entries each. A right leg's torso readings are mirrored (``up_y``, ``velocity_y``,
    ``spin_x`` and ``spin_z`` negated), so that mirroring the robot left-right maps each leg's
    observation to its partner's unchanged, and mirrored legs can share a policy. ``state()``:
    every leg's angles (agent order, swing then lift), then their velocities, then the torso's
    readings unmirrored (``state_space``, float32), for central critics. ``roles`` and
    ``mirror_pairs`` are the discrete face's.

    ## Starting State
    ``init``: a zone string in agent order (``"BCBCBC"``), ``"random"`` or an array of zone
    indices, as on the discrete face; ``reset(options={"init": ...})`` overrides it for one
    episode (any other reset option is a ValueError). The legs start at those zones' postures
    (plus uniform noise of half-width ``reset_noise_scale``), the servos holding them while the
    body settles for ``settle_time``. All randomness comes from ``reset(seed=...)``; the physics
    is deterministic.

    ## Rewards
    The odometer's advance in clicks over the control period (``clicks_per_stroke`` clicks for a
    foot's stroke from its front zone posture to its back one, as on the discrete face); on a
    fall, minus ``fall_penalty * clicks_per_stroke`` times the control period's share of a
    decision period (``control_period / (frame_skip * timestep)``), so that walking and falling
    cost per simulated second what they cost on the discrete face. With ``odometer="integer"``
    the reward is the change of the integer odometer reading.

    ## Episode End
    - Termination: the robot falls and ``terminate_on_fall=True``. A fall is the discrete face's
      (the torso too low, touching the surface, tilted past ``fall_tilt``, or leaning on a foot
      whose lift target is above half ``lift_angle``), checked at the end of every control period.
    - Truncation: ``max_cycles`` control periods.

    After either, ``agents`` is empty and ``step`` raises until ``reset``. A simulation that
    diverges (NaN, absurd positions or speeds, a MuJoCo warning) raises
    :class:`~hexapod_envs.physics.PhysicsDivergence` naming the robot and its step, and so does
    every step after it until ``reset``: it is never returned as a reward.

    ## Information
    Per leg, a fresh dict: ``odometer`` (clicks walked since reset), ``displacement`` (clicks
    walked this control period, before any fall penalty), ``fallen`` (this control period fell)
    and ``zones`` (the measured joint zone string).

    ## Arguments
    The robot's options mean what they mean on the kinematic model (see
    :class:`~hexapod_envs.parallel.HexapodParallelEnv`): ``n_pairs=3``, ``zones=3``,
    ``coupling='full'``, ``init='random'``, ``fall_penalty=1.0``, ``clicks_per_stroke=12.0``,
    ``terminate_on_fall=False``, ``odometer='continuous'`` and ``max_cycles=100`` (control
    periods per episode). The options of the discrete faces only are refused
    (:data:`~hexapod_envs.presets.DISCRETE_ONLY`): ``basis`` (a leg's action is its joints' servo
    targets, not a basis behaviour), ``obs_type`` (a leg observes joint angles and the torso, not
    zones), ``p_fail`` (no basis behaviour is there to fail; the legs fail physically) and
    ``faults`` (a fault is a basis behaviour's); so is ``slip_std``, as on the discrete face (the
    feet slip on the belt by themselves).

    ``control_period=None``: seconds each action is held, a positive multiple of ``timestep`` of
    at most as many substeps as a decision step may have (a ValueError otherwise); None: the
    discrete face's decision period ``frame_skip * timestep`` (0.3 s by default).

    ``render_mode=None``: as on the discrete face
    (:class:`~hexapod_envs.physics.envs.PhysicsParallelEnv`).

    The body's physical parameters are options as on the discrete face (one per field of
    :class:`~hexapod_envs.physics.params.PhysicsParams`, which documents each), validated alike;
    ``phase_delay`` (the discrete face's phasing) is replayed here only by
    :class:`~hexapod_envs.physics.references.ZonePostureController`.
    """

    metadata: ClassVar[dict[str, Any]] = {
        "name": "hexapod_gait_physics_continuous_v0",
        "render_modes": ["ansi", "human", "rgb_array"],
        "is_parallelizable": True,
        "render_fps": 1.0 / 0.3,
    }

    def __init__(
        self,
        max_cycles: int = 100,
        render_mode: str | None = None,
        control_period: float | None = None,
        **options: Any,
    ) -> None:
        self.max_cycles = check.integer("max_cycles", max_cycles, 1)
        modes = self.metadata["render_modes"]
        self.render_mode = check.optional_choice("render_mode", render_mode, modes)
        self.robots = CONTINUOUS.robots(options, 1)
        self.body = ContinuousBody(self.robots, control_period)
        self.model = self.robots.model
        self.config = self.model.config
        self.metadata = {**self.metadata, "render_fps": 1.0 / self.body.control_period}
        morphology = self.model.morphology
        self.possible_agents = list(morphology.names)
        self.agents: list[str] = []
        self.roles = dict(morphology.roles)
        self.mirror_pairs = morphology.mirror_pairs
        self._observation_spaces = {
            name: self.body.observation_space(i) for i, name in enumerate(self.possible_agents)
        }
        box = spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
        self._action_spaces = {name: box for name in self.possible_agents}
        self.state_space = self.body.state_space()
        self.np_random: np.random.Generator | None = None
        self._steps = 0
        self._started = False
        self._fallen = False
        self._warned_reset_keys: set[str] = set()
        self._renderer = EpisodeRenderer(
            self.model, self.render_mode, functools.partial(CONTINUOUS.picture, self.robots)
        )

    def reset(
        self, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, np.ndarray], dict[str, dict[str, Any]]]:
        init = self._start(seed, options)
        self.robots.reset(self.np_random, init)
        self.agents = self.possible_agents[:]
        self._started, self._fallen, self._steps = True, False, 0
        self._renderer.record(self.robots.zones[0], fallen=False, reset=True)
        if self.render_mode == "human":
            self.render()
        return self._observations_and_infos(0.0)

    def step(self, actions: dict[str, Any]) -> tuple[dict, dict, dict, dict, dict]:
        self._check_running()
        outcome = self.body.step(_leg_actions(self.agents, actions))
        self._fallen = bool(outcome.fallen[0])
        self._renderer.record(self.robots.zones[0], self._fallen)
        terminated = self._fallen and bool(self.config.terminate_on_fall)
        observations, infos = self._observations_and_infos(float(outcome.clicks[0]))
        return self._end_step(observations, infos, float(outcome.reward[0]), terminated)

    def state(self) -> np.ndarray:
        """Return every joint's angle and velocity and the torso's readings (float32,
        ``state_space``)."""
        return self.body.state()

    def _observations_and_infos(self, displacement: float) -> tuple[dict, dict]:
        observations = dict(zip(self.possible_agents, self.body.observations(), strict=True))
        info = {
            "odometer": float(self.robots.odometer[0]),
            "displacement": displacement,
            "fallen": self._fallen,
            "zones": self.model.discretization.format(self.robots.zones[0]),
        }
        return observations, {name: info.copy() for name in self.possible_agents}


class PhysicsContinuousCentralEnv(HexapodCentralEnv):
    """Walk the hexapod's MuJoCo body under one central controller that sets every joint's servo
    target.

    A Gymnasium ``Env``; the multi-agent view of the same body is
    :class:`PhysicsContinuousParallelEnv`.

    ## Description
    The body of :class:`PhysicsContinuousParallelEnv` (its Description), driven by one action of
    every joint.

    ## Action Space
    ``Box(-1, 1, (2 * n_legs,), float32)``: every leg's (swing, lift) servo targets in agent
    order, each mapped as in :class:`PhysicsContinuousParallelEnv`; clipped to ``[-1, 1]``, NaN
    or a wrong shape is a ValueError.

    ## Observation Space
    float32 ``Box``, unbounded: the multi-agent face's ``state()``: every leg's swing and lift
    angles (agent order, swing then lift), then their velocities, then the torso's readings
    (:data:`~hexapod_envs.physics.layout.TORSO_READING`).

    ## Starting State
    As in :class:`PhysicsContinuousParallelEnv`.

    ## Rewards
    As in :class:`PhysicsContinuousParallelEnv`: the odometer's advance in clicks over the
    control period, less its share of ``fall_penalty * clicks_per_stroke`` on a fall.

    ## Episode End
    Termination on a fall with ``terminate_on_fall=True`` (a fall as in
    :class:`PhysicsContinuousParallelEnv`, checked at the end of every control period);
    truncation after ``max_episode_steps`` control periods (of ``gymnasium.make``; the preset's
    ``max_cycles``). A diverging simulation raises
    :class:`~hexapod_envs.physics.PhysicsDivergence`, as in :class:`PhysicsContinuousParallelEnv`.

    ## Information
    ``odometer`` (clicks walked since reset), ``displacement`` (clicks walked this control
    period, before any fall penalty) and ``fallen``.

    ## Arguments
    ``render_mode=None`` and ``control_period=None`` as in
    :class:`PhysicsContinuousParallelEnv`, and its options (the robot's, the refused ones
    refused alike, and every physical parameter), with ``max_episode_steps`` (of
    ``gymnasium.make``) for ``max_cycles``. ``coupling`` shapes the per-leg views only; it is
    accepted so that one set of options makes both faces.
    """

    backend: ClassVar[Backend] = CONTINUOUS

    def __init__(
        self, render_mode: str | None = None, control_period: float | None = None, **options: Any
    ) -> None:
        super().__init__(render_mode, **options)
        self.body = ContinuousBody(self.robots, control_period)
        self.metadata = {**self.metadata, "render_fps": 1.0 / self.body.control_period}
        self.observation_space = self.body.state_space()
        n = 2 * self.model.n_legs
        self.action_space = spaces.Box(-1.0, 1.0, shape=(n,), dtype=np.float32)

    def _act(self, action: Any) -> StepOutcome:
        """Check ``action`` (every joint's, ``[2 * n_legs]``) and hold its servo targets for a
        control period."""
        joint = np.asarray(action, dtype=np.float64)
        if joint.shape != self.action_space.shape or not np.isfinite(joint).all():
            raise ValueError(
                f"action: expected {self.action_space.shape[0]} finite numbers in [-1, 1], got "
                f"{action!r}"
            )
        return self.body.step(joint.reshape(-1, 2))

    def _observation(self) -> np.ndarray:
        """Return every joint's angle and velocity and the torso's readings (float32)."""
        return self.body.state()
