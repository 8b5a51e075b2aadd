"""``Kafka``: the paper's Q-learning setting (3 zones, full coupling, cyclic basis,
``init="BCBCBC"``, 10 steps per episode)."""

from hexapod_envs.parallel import preset_functions

parallel_env, env = preset_functions("Kafka", __name__)
