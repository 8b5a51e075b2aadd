"""Registration of the presets in PettingZoo's and Gymnasium's registries, run when
``hexapod_envs`` is imported (neither has plugin entry points)."""

from __future__ import annotations

import gymnasium
import pettingzoo

from hexapod_envs.presets import PRESETS

PETTINGZOO_MODULES = {
    "Kafka": "hexapod_envs.kafka_v0",
    "Cruse": "hexapod_envs.cruse_v0",
    "HexapodGait": "hexapod_envs.hexapod_gait_v0",
}
"""Preset name -> its versioned module (with ``parallel_env`` and ``env``)."""


def pettingzoo_id(preset: str) -> str:
    """The registered id of a preset, ``hexapod_envs/<Preset>-v0``."""
    return f"hexapod_envs/{preset}-v0"


def register_pettingzoo_envs() -> None:
    """Register every preset for ``pettingzoo.make("parallel" | "aec", id)``; idempotent."""
    for preset, module in PETTINGZOO_MODULES.items():
        env_id = pettingzoo_id(preset)
        for env_type, registry, entry in (
            ("parallel", pettingzoo.parallel_registry, "parallel_env"),
            ("aec", pettingzoo.aec_registry, "env"),
        ):
            if env_id not in registry:
                pettingzoo.register(
                    env_type,
                    env_id,
                    entry_point=f"{module}:{entry}",
                    max_cycles=PRESETS[preset].max_cycles,
                )


def register_gymnasium_envs() -> None:
    """Register every preset as ``hexapod_envs/<Preset>Central-v0`` for ``gymnasium.make`` (the
    central env, time limit ``max_cycles``) and ``gymnasium.make_vec`` (the batched
    ``HexapodVectorEnv``); idempotent."""
    for preset, spec in PRESETS.items():
        env_id = f"hexapod_envs/{preset}Central-v0"
        if env_id not in gymnasium.registry:
            gymnasium.register(
                id=env_id,
                entry_point="hexapod_envs.central:HexapodCentralEnv",
                vector_entry_point="hexapod_envs.vector:HexapodVectorEnv",
                max_episode_steps=spec.max_cycles,
                kwargs=dict(spec.kwargs),
            )
