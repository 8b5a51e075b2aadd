"""``KafkaPhysics``: the ``Kafka`` preset (3 zones, full coupling, cyclic basis,
``init="BCBCBC"``, 10 steps per episode) on the MuJoCo body
(:class:`~hexapod_envs.physics.envs.PhysicsParallelEnv`)."""

from hexapod_envs.parallel import preset_functions
from hexapod_envs.physics.envs import PhysicsParallelEnv

parallel_env, env = preset_functions("Kafka", __name__, PhysicsParallelEnv)
