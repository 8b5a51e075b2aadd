"""``CrusePhysicsContinuous``: the ``Cruse`` preset's robot (4 zones, sparse coupling,
``init="random"``) on the continuous face of the MuJoCo body
(:class:`~hexapod_envs.physics.continuous.PhysicsContinuousParallelEnv`; the preset's ``basis``
is left out, as there)."""

from hexapod_envs.parallel import PresetAECEnv, PresetEnv
from hexapod_envs.physics.continuous import PhysicsContinuousParallelEnv
from hexapod_envs.presets import DISCRETE_ONLY

parallel_env = PresetEnv("Cruse", __name__, PhysicsContinuousParallelEnv, DISCRETE_ONLY)
env = PresetAECEnv(parallel_env)
