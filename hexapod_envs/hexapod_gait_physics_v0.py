"""``HexapodGaitPhysics``: every option open, with the defaults of
:class:`~hexapod_envs.physics.envs.PhysicsParallelEnv` (the MuJoCo body)."""

from hexapod_envs.parallel import PresetAECEnv, PresetEnv
from hexapod_envs.physics.envs import PhysicsParallelEnv

parallel_env = PresetEnv("HexapodGait", __name__, PhysicsParallelEnv)
env = PresetAECEnv(parallel_env)
