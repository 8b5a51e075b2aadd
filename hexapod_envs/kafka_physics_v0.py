"""``KafkaPhysics``: the ``Kafka`` preset (3 zones, full coupling, cyclic basis,
``init="BCBCBC"``, 10 steps per episode) on the MuJoCo body
(:class:`~hexapod_envs.physics.envs.PhysicsParallelEnv`)."""

from hexapod_envs.parallel import PresetAECEnv, PresetEnv
from hexapod_envs.physics.envs import PhysicsParallelEnv

parallel_env = PresetEnv("Kafka", __name__, PhysicsParallelEnv)
env = PresetAECEnv(parallel_env)
