"""``HexapodGaitPhysics``: every option open, with the defaults of
:class:`~hexapod_envs.physics.envs.PhysicsParallelEnv` (the MuJoCo body)."""

from hexapod_envs.parallel import preset_functions
from hexapod_envs.physics.envs import PhysicsParallelEnv

parallel_env, env = preset_functions("HexapodGait", __name__, PhysicsParallelEnv)
