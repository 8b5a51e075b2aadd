"""``Cruse``: the paper's cellular-automaton / GA setting (4 zones, sparse coupling, cyclic basis,
``init="random"``)."""

from hexapod_envs.parallel import preset_functions

parallel_env, env = preset_functions("Cruse", __name__)
