"""``Kafka``: the paper's Q-learning setting (3 zones, full coupling, cyclic basis,
``init="BCBCBC"``, 10 steps per episode)."""

from hexapod_envs.parallel import preset_factories

parallel_env, env = preset_factories("Kafka", __name__)
