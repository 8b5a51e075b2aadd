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
- :mod:`~hexapod_envs.physics.walking`: joint policies walked on new physics robots, from a seed
  (:func:`hexapod_envs.walking.walk` on them);
- :mod:`~hexapod_envs.physics.agreement`: how often the kinematic model and the body agree.

How the defaults were chosen, and what the body was measured to do: docs/design.md §8.
"""

from hexapod_envs.physics.agreement import Agreement, measure_agreement
from hexapod_envs.physics.engine import PhysicsDivergence
from hexapod_envs.physics.mjcf import build_mjcf
from hexapod_envs.physics.params import RIGS, PhysicsParams
from hexapod_envs.physics.postures import Postures, zone_postures
from hexapod_envs.physics.render import PhysicsRenderer, walk_gif, write_gif
from hexapod_envs.physics.robots import PhysicsRobotBatch
from hexapod_envs.physics.walking import walk_body
from hexapod_envs.walking import Walk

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
    "walk_body",
    "walk_gif",
    "write_gif",
    "zone_postures",
]
