"""hexapod_envs: the kinematic treadmill hexapod of Barfoot, Earon & D'Eleuterio, as PettingZoo,
Gymnasium and batched numpy environments, with exact analysis of its optimum and of controllers."""

from hexapod_envs import registration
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
    "Discretization",
    "HexapodConfig",
    "HexapodModel",
    "HexapodParallelEnv",
    "JointTables",
    "Morphology",
    "gait_diagram",
]

registration.register_pettingzoo_envs()
if hasattr(registration, "register_gymnasium_envs"):  # added by the Gymnasium central env
    registration.register_gymnasium_envs()
