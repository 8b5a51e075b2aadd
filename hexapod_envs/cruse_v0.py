"""``Cruse``: the paper's cellular-automaton / GA setting (4 zones, sparse coupling, cyclic basis,
``init="random"``)."""

from hexapod_envs.parallel import PresetAECEnv, PresetEnv

parallel_env = PresetEnv("Cruse", __name__)
env = PresetAECEnv(parallel_env)
