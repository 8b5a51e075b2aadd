"""``CrusePhysics``: the ``Cruse`` preset (4 zones, sparse coupling, cyclic basis,
``init="random"``) on the MuJoCo body (:class:`~hexapod_envs.physics.envs.PhysicsParallelEnv`)."""

from hexapod_envs.parallel import PresetAECEnv, PresetEnv
from hexapod_envs.physics.envs import PhysicsParallelEnv

parallel_env = PresetEnv("Cruse", __name__, PhysicsParallelEnv)
env = PresetAECEnv(parallel_env)
