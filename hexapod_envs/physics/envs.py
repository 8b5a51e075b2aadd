"""Every env face of the kinematic hexapod over the MuJoCo body: the same classes with the
:data:`~hexapod_envs.physics.backend.PHYSICS` backend (PettingZoo parallel and AEC, the
centralized Gymnasium env, the vector and per-leg batch envs). Their agents, spaces, observations,
reward scale and ``variant`` are the kinematic envs', so learners and controllers move between
them unchanged; their steps are simulated.
"""

from __future__ import annotations

from typing import Any, ClassVar

from hexapod_envs.backend import Backend
from hexapod_envs.central import HexapodCentralEnv
from hexapod_envs.parallel import HexapodParallelEnv
from hexapod_envs.physics.backend import PHYSICS
from hexapod_envs.vector import HexapodBatchEnv, HexapodVectorEnv


def _with_decision_rate(metadata: dict[str, Any], robots) -> dict[str, Any]:
    """Return ``metadata`` with ``render_fps`` one frame per decision step of ``robots``' body
    (as Gymnasium's MuJoCo envs set it from their ``dt``)."""
    return {**metadata, "render_fps": 1.0 / robots.params.decision_period}


class PhysicsParallelEnv(HexapodParallelEnv):
    """Walk the hexapod as a MuJoCo body on a simulated treadmill, each leg an agent.

    All legs share one reward: how far the odometer advanced (a PettingZoo ``ParallelEnv``; its
    AEC twin is ``parallel_to_aec`` of it, the versioned modules' ``env``).

    ## Description
    A box torso on ``2 * n_pairs`` legs (``L1..Ln`` on the left, ``R1..Rn`` on the right,
    numbered from the front), each leg a swing hinge (about the vertical) and a lift hinge (about
    the body's long axis) driven by position servos, with a rigid leg and a capsule foot. With
    ``rig="treadmill"`` the torso is held above an unmotorised belt, free to heave, pitch and
    roll, and the feet push the belt back; with ``rig="ground"`` it is a free body on a plane.
    Each zone of the kinematic model is a posture of a leg (3 zones: ``A`` lifted at mid swing,
    ``B`` down in front, ``C`` down behind; 4 zones ``A -> B -> D -> C``: ``A`` lifted behind,
    ``B`` lifted in front, ``D`` down in front, ``C`` down behind). At every step each leg's basis
    behaviour picks its target zone and the servos drive the legs to their target postures for
    ``frame_skip`` substeps of ``timestep`` seconds, phased: a leg leaving the ground lifts first
    and swings after ``phase_delay`` of the period, a landing leg swings first and lowers after.
    Each leg's zone is then measured as the posture nearest its joint angles, so a leg that was
    blocked or dragged is seen where it is. The robot falls when its torso sags below
    ``fall_height`` of its standing height, touches the surface, leans on a foot its servo holds
    lifted, or tilts past ``fall_tilt``.

    The zones, basis behaviours, coupling, observations and reward scale are the kinematic
    model's, and so is ``variant``: a lookup-table controller of a kinematic env of the same
    variant loads and runs here unchanged (docs/design.md §8).

    ## Action Space
    As in :class:`~hexapod_envs.parallel.HexapodParallelEnv`: ``Discrete(M)`` per leg, the basis
    behaviours. An action that would change a leg's zone fails (the leg stays) with probability
    ``p_fail``, on top of the body's own failures: a leg that is blocked or dragged is measured
    where it is.

    ## Observation Space
    As in :class:`~hexapod_envs.parallel.HexapodParallelEnv` (every ``obs_type``, ``state()``,
    ``roles``, ``mirror_pairs``), of the measured zones.

    ## Starting State
    ``init``: a zone string in agent order (``"BCBCBC"``), ``"random"`` (uniform over joint
    states) or an array of zone indices; ``reset(options={"init": ...})`` overrides it for one
    episode (any other reset option is a ValueError). The legs start at those zones' postures
    (plus uniform noise of half-width ``reset_noise_scale`` on every joint), the servos holding
    them while the body settles for ``settle_time``; the zones are then measured. All randomness
    (starts, noise, ``p_fail``) comes from ``reset(seed=...)``; the physics itself is
    deterministic.

    ## Rewards
    The odometer's advance in clicks: the belt's travel (the torso's forward travel on the ground
    rig), ``clicks_per_stroke`` clicks for a foot's stroke from its front posture to its back
    one, so that a perfect tripod would walk the kinematic model's 6.0 clicks per step with 3
    zones and 4.0 with 4; minus ``fall_penalty * clicks_per_stroke`` on a fall. With
    ``odometer="integer"`` the reward is the change of the integer odometer reading.

    ## Episode End
    As in :class:`~hexapod_envs.parallel.HexapodParallelEnv` (termination on a fall with
    ``terminate_on_fall=True``, truncation after ``max_cycles`` steps), a fall being the body's
    own (see the Description). A simulation that diverges (NaN, absurd positions or speeds, a
    MuJoCo warning) raises :class:`~hexapod_envs.physics.PhysicsDivergence` naming the robot and
    its step, and so does every step after it until ``reset``: it is never returned as a reward.

    ## Information
    As in :class:`~hexapod_envs.parallel.HexapodParallelEnv`, ``zones`` being the measured joint
    zones.

    ## Arguments
    The robot's options mean what they mean on the kinematic model (see
    :class:`~hexapod_envs.parallel.HexapodParallelEnv`): ``n_pairs=3``, ``zones=3``,
    ``basis='cyclic'``, ``coupling='full'``, ``obs_type='multidiscrete'``, ``init='random'``,
    ``p_fail=0.0``, ``faults={}``, ``fall_penalty=1.0``, ``clicks_per_stroke=12.0``,
    ``terminate_on_fall=False``, ``odometer='continuous'`` and ``max_cycles=100`` (steps per
    episode). ``slip_std`` is refused: the feet slip on the belt by themselves here.

    ``render_mode=None``: ``"ansi"`` (the gait diagram of the episode's latest 1024 steps),
    ``"human"`` (the same, live in the terminal) or ``"rgb_array"`` (MuJoCo's 480 x 360 picture
    from a camera beside the robot; it needs OpenGL: on a machine without a display set
    ``MUJOCO_GL=egl`` before ``mujoco`` is imported, or the first render raises a RuntimeError
    that says so).

    The body's physical parameters are options too, one per field of
    :class:`~hexapod_envs.physics.params.PhysicsParams` (``torso_mass``, ``swing_kp``,
    ``frame_skip``, ...), which documents each one's meaning, unit and default. They are validated
    when the env is made (a ValueError naming the parameter); any other option name is a
    ValueError listing the options.
    """

    metadata: ClassVar[dict[str, Any]] = {
        **HexapodParallelEnv.metadata,
        "name": "hexapod_gait_physics_v0",
    }
    backend: ClassVar[Backend] = PHYSICS

    def __init__(self, max_cycles: int = 100, render_mode: str | None = None, **options: Any):
        super().__init__(max_cycles, render_mode, **options)
        self.metadata = _with_decision_rate(self.metadata, self.robots)


class PhysicsCentralEnv(HexapodCentralEnv):
    """Walk the hexapod as a MuJoCo body on a simulated treadmill under one central controller.

    A Gymnasium ``Env``; the multi-agent view of the same body is :class:`PhysicsParallelEnv`.

    ## Description
    The body of :class:`PhysicsParallelEnv` (its Description), driven by joint actions.

    ## Action Space
    As in :class:`~hexapod_envs.central.HexapodCentralEnv`: ``Discrete(M ** n_legs)``, the joint
    action. A leg's action fails (it stays) with probability ``p_fail``, on top of the body's own
    failures: a leg that is blocked or dragged is measured where it is.

    ## Observation Space
    As in :class:`~hexapod_envs.central.HexapodCentralEnv` (``MultiDiscrete([n_zones] *
    n_legs)``, every leg's zone in agent order), of the measured zones.

    ## Starting State
    As in :class:`PhysicsParallelEnv`.

    ## Rewards
    As in :class:`PhysicsParallelEnv`: the odometer's advance in clicks, less
    ``fall_penalty * clicks_per_stroke`` on a fall.

    ## Episode End
    As in :class:`~hexapod_envs.central.HexapodCentralEnv` (termination on a fall with
    ``terminate_on_fall=True``, truncation after ``max_episode_steps``), a fall being the body's
    own; a diverging simulation raises :class:`~hexapod_envs.physics.PhysicsDivergence`, as in
    :class:`PhysicsParallelEnv`.

    ## Information
    As in :class:`~hexapod_envs.central.HexapodCentralEnv`: ``odometer``, ``displacement``
    (before any fall penalty) and ``fallen``.

    ## Arguments
    :class:`PhysicsParallelEnv`'s (the robot's options, ``render_mode`` and every physical
    parameter), with ``max_episode_steps`` (of ``gymnasium.make``) for ``max_cycles``.
    ``coupling`` and ``obs_type`` shape the per-leg views only; they are accepted so that one set
    of options makes every API.
    """

    backend: ClassVar[Backend] = PHYSICS

    def __init__(self, render_mode: str | None = None, **options: Any) -> None:
        super().__init__(render_mode, **options)
        self.metadata = _with_decision_rate(self.metadata, self.robots)


class PhysicsVectorEnv(HexapodVectorEnv):
    """Step ``num_envs`` centralized hexapods on the MuJoCo body as one Gymnasium ``VectorEnv``.

    The :class:`~hexapod_envs.vector.HexapodVectorEnv` (spaces, seeding, next-step autoreset) over
    simulated robots, stepped together on MuJoCo's own threads (one per core, at most
    ``num_envs`` and at most ``OMP_NUM_THREADS`` where that is set:
    :func:`~hexapod_envs.physics.engine.default_threads`; bit for bit the robots stepped alone).
    The keyword arguments are :class:`PhysicsCentralEnv`'s, robot and body options alike. A
    diverging simulation raises :class:`~hexapod_envs.physics.PhysicsDivergence` naming the robot
    and its step."""

    backend: ClassVar[Backend] = PHYSICS


class PhysicsBatchEnv(HexapodBatchEnv):
    """Step ``num_envs`` hexapods on the MuJoCo body whose legs are agents, as arrays ``[N, legs]``.

    For batched multi-agent learners: the :class:`~hexapod_envs.vector.HexapodBatchEnv` (spaces,
    per-leg observation indices, seeding, next-step autoreset) over simulated robots, stepped
    together as in :class:`PhysicsVectorEnv`. The keyword arguments are
    :class:`PhysicsParallelEnv`'s, robot and body options alike (``obs_type`` accepted and unused:
    observations here are always indices)."""

    backend: ClassVar[Backend] = PHYSICS
