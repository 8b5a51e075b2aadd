"""``HexapodGait``: every option open, with the defaults of :class:`HexapodParallelEnv`."""

from hexapod_envs.parallel import preset_factories

parallel_env, env = preset_factories("HexapodGait", __name__)
