"""``Cruse``: the paper's cellular-automaton / GA setting (4 zones, sparse coupling, cyclic basis,
``init="random"``)."""

from hexapod_envs.parallel import preset_factories

parallel_env, env = preset_factories("Cruse", __name__)
