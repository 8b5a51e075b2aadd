"""``KafkaPhysicsContinuous``: the ``Kafka`` preset's robot (3 zones, full coupling,
``init="BCBCBC"``, 10 steps per episode) on the continuous face of the MuJoCo body
(:class:`~hexapod_envs.physics.continuous.PhysicsContinuousParallelEnv`: each leg sets its joints'
servo targets; the preset's ``basis`` means nothing there and is left out)."""

from hexapod_envs.parallel import PresetAECEnv, PresetEnv
from hexapod_envs.physics.continuous import PhysicsContinuousParallelEnv
from hexapod_envs.presets import DISCRETE_ONLY

parallel_env = PresetEnv("Kafka", __name__, PhysicsContinuousParallelEnv, DISCRETE_ONLY)
env = PresetAECEnv(parallel_env)
