"""Every physical parameter of the MuJoCo body, with its default, in one frozen dataclass."""

from __future__ import annotations

from dataclasses import dataclass

from hexapod_envs import validation as check
from hexapod_envs.morphology import STROKE

RIGS = ("treadmill", "ground")

MAX_DECISION_SUBSTEPS = 10_000
"""The most substeps of a decision step (``frame_skip``): a robot's substep costs some 15 us here,
so a decision step costs at most some 0.15 s a robot."""
MAX_SETTLE_SUBSTEPS = 100_000
"""The most substeps of the settling after a reset (``settle_time / timestep``): at most some
1.5 s a robot reset."""
TIMESTEP_BOUNDS = (1e-6, 0.1)
"""Seconds: below a microsecond, even the most substeps a decision step may have cover 10 ms."""
BODY_UNIT_BOUNDS = (0.01, 10.0)
"""Metres: rewards are belt travel in body units, so they grow as the unit shrinks (the default
body at 1 cm earns down to -120 clicks a step, at 1 um about -1e6)."""
LENGTH_BOUNDS = (1e-3, 10.0)
"""Metres, of the body's other lengths (a foot of radius 1e-9 has no inertia MuJoCo can take)."""
MASS_BOUNDS = (1e-4, 1e3)
"""Kilograms, of every mass."""
LENGTHS = ("torso_thickness", "leg_reach", "leg_drop", "foot_radius")
MASSES = ("torso_mass", "hip_mass", "leg_mass", "foot_mass", "belt_mass")


@dataclass(frozen=True)
class PhysicsParams:
    """The body, its servos, its rig and how a decision step is simulated.

    Lengths are in metres, masses in kilograms, angles in radians, times in seconds. The defaults
    are tuned so that the kinematic model's optimal tripods walk (how: docs/design.md §8.1);
    the morphology (leg names, mount points, stroke) and the zones come from the model's
    configuration.
    """

    rig: str = "treadmill"
    """``"treadmill"``: the torso is held above an unmotorised belt, fixed in x, y and yaw, free to
    heave, pitch and roll; the odometer is the belt's travel. ``"ground"``: a free body on a
    plane; the odometer is the torso's forward (x) travel."""

    body_unit: float = 0.1
    """Metres per body unit of the kinematic model: mounts are ``body_unit`` apart along the body
    and ``2 * body_unit`` across it, and a foot's stroke is ``0.8 * body_unit``."""

    torso_mass: float = 0.6
    """Mass of the box torso."""

    torso_thickness: float = 0.04
    """Height of the box torso (its length and width follow the mount points)."""

    hip_mass: float = 0.01
    """Mass of each hip, the link between a leg's swing hinge and its lift hinge."""

    leg_mass: float = 0.02
    """Mass of each rigid leg (the rod from the lift hinge to the foot)."""

    foot_mass: float = 0.03
    """Mass of each capsule foot."""

    leg_reach: float = 0.1
    """Horizontal distance from a leg's mount to its foot at zero swing and lift."""

    leg_drop: float = 0.08
    """Vertical distance from a leg's mount (at the torso's mid-height) down to its foot's centre
    at zero lift: with ``foot_radius`` it sets the standing height."""

    foot_radius: float = 0.012
    """Radius of the capsule foot."""

    lift_angle: float = 0.45
    """Lift hinge angle of an airborne zone (a ground zone's is 0): the foot rises by about
    ``leg_reach * sin(lift_angle) + leg_drop * (1 - cos(lift_angle))``."""

    swing_kp: float = 5.0
    """Position gain of the swing servos (N m / rad)."""

    lift_kp: float = 20.0
    """Position gain of the lift servos (N m / rad)."""

    swing_timeconst: float = 0.05
    """Time constant of the first-order filter through which a swing servo's target follows its
    command (MuJoCo's position actuator ``timeconst``): how smoothly a leg strokes; 0 for none."""

    lift_timeconst: float = 0.0
    """The same for the lift servos."""

    swing_damping: float = 0.4
    """Damping of the swing hinges (N m s / rad)."""

    lift_damping: float = 0.2
    """Damping of the lift hinges (N m s / rad)."""

    armature: float = 0.0005
    """Rotor inertia added to every leg hinge (kg m^2): it keeps the light legs stable."""

    friction: float = 1.0
    """Sliding friction coefficient between the feet and the belt or ground."""

    timestep: float = 0.004
    """Physics substep."""

    frame_skip: int = 75
    """Substeps per decision step: the decision period is ``frame_skip * timestep``."""

    phase_delay: float = 0.4
    """The phased basis behaviour, as a fraction of the decision period: a leg that leaves the
    ground lifts at once and swings only after this fraction; a leg that lands swings at once and
    lowers only after it. 0 sets both servos to the target posture at once."""

    belt_mass: float = 0.1
    """Mass of the treadmill belt (treadmill rig)."""

    belt_damping: float = 1.0
    """Viscous damping of the belt's slide (N s / m): the rollers' friction (treadmill rig)."""

    settle_time: float = 0.5
    """Simulated time after a reset, servos holding the initial postures, before the first step."""

    fall_height: float = 0.85
    """A fall: the torso's centre below this fraction of its standing height above the surface."""

    fall_tilt: float = 0.35
    """A fall: the torso's vertical axis tilted by more than this angle."""

    touch_margin: float = 0.002
    """A fall: the torso's lowest corner within this distance of the belt or ground."""

    reset_noise_scale: float = 0.0
    """Uniform noise of this half-width added to every leg joint's initial angle at reset."""

    def __post_init__(self) -> None:
        check.choice("rig", self.rig, RIGS)
        check.number("body_unit", self.body_unit, *BODY_UNIT_BOUNDS)
        check.number("timestep", self.timestep, *TIMESTEP_BOUNDS)
        for name in LENGTHS:
            check.number(name, getattr(self, name), *LENGTH_BOUNDS)
        for name in MASSES:
            check.number(name, getattr(self, name), *MASS_BOUNDS)
        for name in ("swing_kp", "lift_kp"):
            check.number(name, getattr(self, name), 0.0, low_open=True)
        for name in (
            "swing_damping",
            "lift_damping",
            "swing_timeconst",
            "lift_timeconst",
            "armature",
            "friction",
            "belt_damping",
            "settle_time",
            "touch_margin",
            "reset_noise_scale",
        ):
            check.number(name, getattr(self, name), 0.0)
        check.number("lift_angle", self.lift_angle, 0.0, 1.5, low_open=True)
        check.integer("frame_skip", self.frame_skip, 1, MAX_DECISION_SUBSTEPS)
        if self.settle_substeps > MAX_SETTLE_SUBSTEPS:
            raise ValueError(
                f"settle_time: expected at most {MAX_SETTLE_SUBSTEPS} substeps of timestep "
                f"{self.timestep} ({MAX_SETTLE_SUBSTEPS * self.timestep:g} s), got "
                f"{self.settle_time!r} ({self.settle_substeps} substeps)"
            )
        check.number("phase_delay", self.phase_delay, 0.0, 1.0, high_open=True)
        check.number("fall_height", self.fall_height, 0.0, 1.0, high_open=True)
        check.number("fall_tilt", self.fall_tilt, 0.0, 1.5, low_open=True)
        stroke_half = STROKE / 2 * self.body_unit
        if stroke_half >= self.leg_reach:
            raise ValueError(
                f"leg_reach: expected more than half a stroke ({STROKE / 2} * body_unit = "
                f"{stroke_half}), got {self.leg_reach!r}"
            )
        if self.torso_thickness / 2 >= self.leg_drop:
            raise ValueError(
                f"torso_thickness: expected less than 2 * leg_drop = {2 * self.leg_drop} "
                f"(the torso must clear the surface), got {self.torso_thickness!r}"
            )

    @property
    def settle_substeps(self) -> int:
        """Substeps of the settling after a reset."""
        return round(self.settle_time / self.timestep)

    @property
    def decision_period(self) -> float:
        """Simulated seconds per decision step."""
        return self.frame_skip * self.timestep
