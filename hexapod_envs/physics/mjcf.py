"""The robot as MJCF, generated from the morphology and the physical parameters.

A box torso; at each mount point of the kinematic model (scaled by ``body_unit``, on the torso's
side at its mid-height) a hip on a swing hinge about the vertical axis, and on it a rigid leg on a
lift hinge about the body's long axis, a rod out and down to a capsule foot. The left legs' hinges
turn about ``-z`` and ``+x``, the right legs' about ``+z`` and ``-x``: positive swing moves a foot
forward and positive lift raises it on both sides. Each hinge has a position servo. Only the
feet and the torso touch the belt (or ground), and nothing else touches anything.

Names (for ``model.joint(...)`` and friends): joints ``<leg>_swing`` and ``<leg>_lift`` and
their actuators of the same names, in agent order, swing first; bodies ``torso``, ``belt``
(treadmill rig); geoms ``torso``, ``surface`` (the belt's or the ground's), ``<leg>_foot``; the
treadmill's torso joints ``heave``, ``pitch``, ``roll``, the belt's ``belt``; the ground rig's
torso joint ``root``; the camera ``side``.
"""

from __future__ import annotations

from hexapod_envs.morphology import Morphology
from hexapod_envs.physics.params import PhysicsParams
from hexapod_envs.physics.postures import swing_front

BELT_HALF_LENGTH = 2.0
"""Half the belt's length (m); the batch moves it back by whole metres (a texture period) before
its end nears the feet, which a uniform belt does not feel."""
BELT_HALF_WIDTH = 0.6
MAX_FRAME = (1280, 960)
"""The largest frame (width, height) the model's offscreen buffer renders."""
BELT_HALF_THICKNESS = 0.01


def torso_half_size(morphology: Morphology, params: PhysicsParams) -> tuple[float, float, float]:
    """Return ``(x, y, z)`` half sizes of the torso box: half a body unit past the first and last
    mounts, the mounts on its sides."""
    unit = params.body_unit
    return morphology.n_pairs / 2 * unit, unit, params.torso_thickness / 2


FOOT_HALF_LENGTH = 0.5
"""A foot capsule's half length (its cylinder part), in foot radii; the capsule is upright at
zero lift."""


def standing_height(params: PhysicsParams) -> float:
    """Return the torso centre's height above the surface with every foot down (lift 0): a foot's
    lowest point is ``leg_drop`` below the mount plus the capsule's half length and radius."""
    return params.leg_drop + (1 + FOOT_HALF_LENGTH) * params.foot_radius


def _f(*values: float) -> str:
    return " ".join(f"{v:.6g}" for v in values)


def _leg(name: str, x: float, y: float, left: bool, params: PhysicsParams) -> str:
    out = 1.0 if left else -1.0  # the side the leg points to
    reach, drop, r = params.leg_reach, params.leg_drop, params.foot_radius
    hip_inertia = 0.4 * params.hip_mass * r**2
    return f"""
      <body name="{name}_hip" pos="{_f(x, y, 0)}">
        <joint name="{name}_swing" axis="{_f(0, 0, -out)}" damping="{params.swing_damping:.6g}"
               armature="{params.armature:.6g}"/>
        <inertial pos="0 0 0" mass="{params.hip_mass:.6g}" diaginertia="{_f(*[hip_inertia] * 3)}"/>
        <body name="{name}_leg">
          <joint name="{name}_lift" axis="{_f(out, 0, 0)}" damping="{params.lift_damping:.6g}"
                 armature="{params.armature:.6g}"/>
          <geom name="{name}_rod" type="capsule" fromto="{_f(0, 0, 0, 0, out * reach, -drop)}"
                size="{r / 3:.6g}" mass="{params.leg_mass:.6g}" contype="0" conaffinity="0"
                material="leg"/>
          <geom name="{name}_foot" type="capsule" size="{_f(r, FOOT_HALF_LENGTH * r)}"
                pos="{_f(0, out * reach, -drop)}" zaxis="0 0 1" mass="{params.foot_mass:.6g}"
                contype="0" conaffinity="1" condim="3" material="foot"
                friction="{params.friction:.6g} 0.005 0.0001"/>
        </body>
      </body>"""


def build_mjcf(morphology: Morphology, params: PhysicsParams) -> str:
    """Return the MJCF of the robot on its rig."""
    hx, hy, hz = torso_half_size(morphology, params)
    height = standing_height(params)
    legs = "".join(
        _leg(name, x * params.body_unit, y * params.body_unit, y > 0, params)
        for name, (x, y) in zip(morphology.names, morphology.mounts, strict=True)
    )
    front = swing_front(params)
    actuators = "".join(
        f"""
    <position name="{name}_swing" joint="{name}_swing" kp="{params.swing_kp:.6g}"
              timeconst="{params.swing_timeconst:.6g}" ctrlrange="{_f(-2 * front, 2 * front)}"/>
    <position name="{name}_lift" joint="{name}_lift" kp="{params.lift_kp:.6g}"
              timeconst="{params.lift_timeconst:.6g}"
              ctrlrange="{_f(-0.5, params.lift_angle + 0.5)}"/>"""
        for name in morphology.names
    )
    surface = (
        f'friction="{params.friction:.6g} 0.005 0.0001" contype="1" conaffinity="0" condim="3"'
    )
    if params.rig == "treadmill":
        rig = f"""
    <geom name="frame" type="box" size="{_f(BELT_HALF_LENGTH, 0.02, 0.02)}"
          pos="{_f(0, BELT_HALF_WIDTH + 0.02, -BELT_HALF_THICKNESS)}" material="frame"
          contype="0" conaffinity="0"/>
    <body name="belt" pos="{_f(0, 0, -BELT_HALF_THICKNESS)}">
      <joint name="belt" type="slide" axis="1 0 0" damping="{params.belt_damping:.6g}"/>
      <geom name="surface" type="box" mass="{params.belt_mass:.6g}" material="belt"
            size="{_f(BELT_HALF_LENGTH, BELT_HALF_WIDTH, BELT_HALF_THICKNESS)}" {surface}/>
    </body>"""
        torso_joints = """
      <joint name="heave" type="slide" axis="0 0 1"/>
      <joint name="pitch" type="hinge" axis="0 1 0"/>
      <joint name="roll" type="hinge" axis="1 0 0"/>"""
    else:
        rig = f"""
    <geom name="surface" type="plane" size="0 0 0.05" material="ground" {surface}/>"""
        torso_joints = """
      <freejoint name="root"/>"""
    return f"""<mujoco model="hexapod_{morphology.n_pairs}_pairs_{params.rig}">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="{params.timestep:.6g}" integrator="implicitfast"/>
  <visual>
    <global offwidth="{MAX_FRAME[0]}" offheight="{MAX_FRAME[1]}"/>
    <quality shadowsize="0" offsamples="0"/>
  </visual>
  <asset>
    <texture name="sky" type="skybox" builtin="gradient" rgb1="0.6 0.7 0.8" rgb2="0.2 0.25 0.3"
             width="32" height="32"/>
    <texture name="checker" type="2d" builtin="checker" rgb1="0.25 0.25 0.28"
             rgb2="0.4 0.4 0.44" width="64" height="64"/>
    <material name="belt" texture="checker" texrepeat="8 8" texuniform="true"/>
    <material name="ground" texture="checker" texrepeat="10 10" texuniform="true"/>
    <material name="frame" rgba="0.5 0.5 0.55 1"/>
    <material name="torso" rgba="0.85 0.6 0.2 1"/>
    <material name="leg" rgba="0.3 0.3 0.35 1"/>
    <material name="foot" rgba="0.15 0.15 0.15 1"/>
  </asset>
  <worldbody>
    <light pos="0 0 2" dir="0 0 -1" directional="true" castshadow="false"/>{rig}
    <body name="torso" pos="{_f(0, 0, height)}">{torso_joints}
      <camera name="side" mode="trackcom" pos="{_f(0.15, -0.75, 0.3)}"
              xyaxes="{_f(1, 0.2, 0, -0.08, 0.4, 0.91)}"/>
      <geom name="torso" type="box" size="{_f(hx, hy, hz)}" mass="{params.torso_mass:.6g}"
            contype="0" conaffinity="1" material="torso"/>{legs}
    </body>
  </worldbody>
  <actuator>{actuators}
  </actuator>
</mujoco>
"""
