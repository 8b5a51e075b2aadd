"""hexapod_envs: the kinematic treadmill hexapod of Barfoot, Earon & D'Eleuterio, as PettingZoo,
Gymnasium and batched numpy environments, with exact analysis of its optimum and of controllers;
and the same envs over a MuJoCo body (:mod:`hexapod_envs.physics`; ``kafka_physics_v0`` and the
other ``*_physics_v0`` modules), imported only when used: importing this package registers every
id without importing ``mujoco``."""

from hexapod_envs import cruse_v0, hexapod_gait_v0, kafka_v0, registration
from hexapod_envs.basis import Basis
from hexapod_envs.config import HexapodConfig
from hexapod_envs.model import HexapodModel, JointTables
from hexapod_envs.morphology import Morphology
from hexapod_envs.parallel import HexapodParallelEnv
from hexapod_envs.presets import PRESETS
from hexapod_envs.rendering import gait_diagram
from hexapod_envs.zones import FOUR_ZONES, THREE_ZONES, Discretization

__all__ = [
    "FOUR_ZONES",
    "PRESETS",
    "THREE_ZONES",
    "Basis",
    "Discretization",
    "HexapodConfig",
    "HexapodModel",
    "HexapodParallelEnv",
    "JointTables",
    "Morphology",
    "cruse_v0",
    "gait_diagram",
    "hexapod_gait_v0",
    "kafka_v0",
]

registration.register_pettingzoo_envs()
registration.register_gymnasium_envs()
