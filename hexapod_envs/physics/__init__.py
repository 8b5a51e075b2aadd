"""The MuJoCo body: the same leg agents on a simulated Kafka, as a second robot backend.

:class:`PhysicsRobotBatch` has the interface of the kinematic backend
(:class:`hexapod_envs.simulator.RobotBatch`): the zones, basis behaviours, observations and
rewards keep their meaning, but a step is simulated (servos, mass, friction, contact) and the
zones are measured from the joint angles afterwards.

- :mod:`~hexapod_envs.physics.params`: every physical parameter, with its default;
- :mod:`~hexapod_envs.physics.mjcf`: the robot on its rig, generated as MJCF;
- :mod:`~hexapod_envs.physics.postures`: zones as postures, phased targets, measured zones;
- :mod:`~hexapod_envs.physics.layout`: where things sit in MuJoCo's state, falls, divergence;
- :mod:`~hexapod_envs.physics.engine`: many robots stepped together on threads;
- :mod:`~hexapod_envs.physics.robots`: the robots themselves;
- :mod:`~hexapod_envs.physics.backend`: them as an env backend (``PHYSICS``), options split and
  refused;
- :mod:`~hexapod_envs.physics.envs`: every env face over it (parallel, AEC, central, vector,
  batch); the versioned modules ``hexapod_envs.kafka_physics_v0``, ``cruse_physics_v0`` and
  ``hexapod_gait_physics_v0`` are its presets;
- :mod:`~hexapod_envs.physics.continuous`: the continuous face of the same body (each leg sets
  its joints' servo targets; PettingZoo and Gymnasium), the versioned modules
  ``hexapod_envs.kafka_physics_continuous_v0`` and ``cruse_physics_continuous_v0`` its presets;
- :mod:`~hexapod_envs.physics.references`: its reference controllers (zone postures, a
  sinusoidal tripod);
- :mod:`~hexapod_envs.physics.render`: frames and GIFs (set ``MUJOCO_GL=egl`` before importing
  this package on a machine without a display);
- :mod:`~hexapod_envs.physics.walking`: joint policies walked in physics, step by step;
- :mod:`~hexapod_envs.physics.agreement`: how often the kinematic model and the body agree.

How the defaults were tuned (the tripods' speeds are the measure, as the servo gains, damping and
decision period only matter together):

- Servos straight to their targets drag the lifting legs along the belt; the phased basis
  behaviour (``phase_delay=0.4``: a leg leaving the ground lifts first, a landing leg swings
  first) removes that.
- A step-like stroke from a stiff servo throws the light legs and the belt: the foot slips, the
  push on the belt pitches the torso (held at its centre) nose up and unloads the front feet,
  and on the stroke's end a coasting belt pitches it nose down. The swing servo's target is
  therefore filtered (``swing_timeconst=0.05`` s) and the servo is soft and well damped
  (``swing_kp=5``, ``swing_damping=0.4``); the lift servo is stiff and unfiltered
  (``lift_kp=20``) so that a foot clears the belt before its swing. The belt is light
  (``belt_mass=0.1`` kg, ``belt_damping=1`` N s/m): with a 0.5 kg belt the 3-zone tripod loses
  a third of its speed.
- ``timestep=0.004`` with MuJoCo's ``implicitfast`` integrator gives the figures of 2 ms (within
  0.15 click/step) at half the cost; ``frame_skip=75`` keeps the 0.3 s decision period.
- Falls: the torso sagging below 85% of its standing height, touching the surface, leaning on a
  foot that its servo holds lifted, or tilting past 0.35 rad. Walking tripods stay well inside
  these; kinematically unstable steps mostly cross them (see :func:`measure_agreement`).

Any one of the masses, servo gains, damping, swing filter, friction, belt parameters, phase delay,
lift angle and armature may change by -30% or +40% alone and both tripods still walk above two
thirds of their kinematic speed (the slowest: 4.3 and 3.5 clicks/step), without a fall.
"""

from hexapod_envs.physics.agreement import Agreement, measure_agreement
from hexapod_envs.physics.engine import PhysicsDivergence
from hexapod_envs.physics.mjcf import build_mjcf
from hexapod_envs.physics.params import RIGS, PhysicsParams
from hexapod_envs.physics.postures import Postures, zone_postures
from hexapod_envs.physics.render import PhysicsRenderer, walk_gif, write_gif
from hexapod_envs.physics.robots import PhysicsRobotBatch
from hexapod_envs.physics.walking import Walk, tripod_policy, walk, walk_robots

__all__ = [
    "RIGS",
    "Agreement",
    "PhysicsDivergence",
    "PhysicsParams",
    "PhysicsRenderer",
    "PhysicsRobotBatch",
    "Postures",
    "Walk",
    "build_mjcf",
    "measure_agreement",
    "tripod_policy",
    "walk",
    "walk_gif",
    "walk_robots",
    "write_gif",
    "zone_postures",
]
