"""``HexapodGait``: every option open, with the defaults of :class:`HexapodParallelEnv`."""

from hexapod_envs.parallel import PresetAECEnv, PresetEnv

parallel_env = PresetEnv("HexapodGait", __name__)
env = PresetAECEnv(parallel_env)
