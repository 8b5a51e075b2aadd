"""``HexapodGait``: every option open, with the defaults of :class:`HexapodParallelEnv`."""

from hexapod_envs.parallel import preset_functions

parallel_env, env = preset_functions("HexapodGait", __name__)
