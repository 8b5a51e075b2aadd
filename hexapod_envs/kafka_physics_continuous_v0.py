"""``KafkaPhysicsContinuous``: the ``Kafka`` preset's robot (its zones, coupling, start and episode
length) on the continuous face of the MuJoCo body
(:class:`~hexapod_envs.physics.continuous.PhysicsContinuousParallelEnv`: each leg sets its joints'
servo targets; the preset's ``basis`` means nothing there and is left out)."""

from hexapod_envs.parallel import preset_factories
from hexapod_envs.physics.continuous import PhysicsContinuousParallelEnv
from hexapod_envs.presets import DISCRETE_ONLY

parallel_env, env = preset_factories(
    "Kafka", __name__, PhysicsContinuousParallelEnv, drop=DISCRETE_ONLY
)
