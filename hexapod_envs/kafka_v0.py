"""``Kafka``: the paper's Q-learning setting (3 zones, full coupling, cyclic basis,
``init="BCBCBC"``, 10 steps per episode)."""

from hexapod_envs.parallel import PresetAECEnv, PresetEnv

parallel_env = PresetEnv("Kafka", __name__)
env = PresetAECEnv(parallel_env)
