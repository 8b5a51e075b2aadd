"""Registration of the presets in PettingZoo's and Gymnasium's registries, run when
``hexapod_envs`` is imported (neither has plugin entry points).

Every preset is registered twice: on the kinematic model (``hexapod_envs/Kafka-v0``) and on the
MuJoCo body (``hexapod_envs/KafkaPhysics-v0``); Kafka's and Cruse's robots also on the body's
continuous face (``hexapod_envs/KafkaPhysicsContinuous-v0``). Entry points are strings, so
registering imports neither the env modules nor ``mujoco``.
"""

from __future__ import annotations

import gymnasium
import pettingzoo

from hexapod_envs.presets import DISCRETE_ONLY, PRESETS

PETTINGZOO_MODULES = {
    "Kafka": "hexapod_envs.kafka_v0",
    "Cruse": "hexapod_envs.cruse_v0",
    "HexapodGait": "hexapod_envs.hexapod_gait_v0",
}
"""Preset name -> its versioned module (with ``parallel_env`` and ``env``)."""
PHYSICS = "Physics"
"""What a physics env's name adds to its preset's: ``KafkaPhysics`` is ``Kafka`` on the body."""
PHYSICS_MODULES = {
    "Kafka": "hexapod_envs.kafka_physics_v0",
    "Cruse": "hexapod_envs.cruse_physics_v0",
    "HexapodGait": "hexapod_envs.hexapod_gait_physics_v0",
}
"""Preset name -> its versioned module on the MuJoCo body."""
CONTINUOUS = "PhysicsContinuous"
"""What a continuous physics env's name adds to its preset's: ``KafkaPhysicsContinuous`` is
``Kafka``'s robot on the body's continuous face."""
CONTINUOUS_MODULES = {
    "Kafka": "hexapod_envs.kafka_physics_continuous_v0",
    "Cruse": "hexapod_envs.cruse_physics_continuous_v0",
}
"""Preset name -> its versioned module on the continuous face of the body."""
CONTINUOUS_CENTRAL = "hexapod_envs.physics.continuous:PhysicsContinuousCentralEnv"
"""The entry point of the continuous face's central env."""
CENTRAL_ENTRY_POINTS = {
    "": ("hexapod_envs.central:HexapodCentralEnv", "hexapod_envs.vector:HexapodVectorEnv"),
    PHYSICS: (
        "hexapod_envs.physics.envs:PhysicsCentralEnv",
        "hexapod_envs.physics.envs:PhysicsVectorEnv",
    ),
}
"""Body suffix of a name -> the central env's and the vector env's entry points."""


def pettingzoo_id(preset: str) -> str:
    """Return the registered id of a preset (or of its physics name, ``KafkaPhysics``),
    ``hexapod_envs/<Preset>-v0``."""
    return f"hexapod_envs/{preset}-v0"


def register_pettingzoo_envs() -> None:
    """Register every preset, on both bodies (and Kafka's and Cruse's robots on the body's
    continuous face), for ``pettingzoo.make("parallel" | "aec", id)``;
    idempotent."""
    modules = {
        **{p: (p, m) for p, m in PETTINGZOO_MODULES.items()},
        **{p + PHYSICS: (p, m) for p, m in PHYSICS_MODULES.items()},
        **{p + CONTINUOUS: (p, m) for p, m in CONTINUOUS_MODULES.items()},
    }
    for name, (preset, module) in modules.items():
        env_id = pettingzoo_id(name)
        max_cycles = PRESETS[preset].max_cycles
        for env_type, registry, entry in (
            ("parallel", pettingzoo.parallel_registry, "parallel_env"),
            ("aec", pettingzoo.aec_registry, "env"),
        ):
            if env_id not in registry:
                pettingzoo.register(
                    env_type, env_id, entry_point=f"{module}:{entry}", max_cycles=max_cycles
                )


def register_gymnasium_envs() -> None:
    """Register every preset, on both bodies, as ``hexapod_envs/<Preset>Central-v0`` and
    ``hexapod_envs/<Preset>PhysicsCentral-v0`` for ``gymnasium.make`` (the central env, time
    limit ``max_cycles``) and ``gymnasium.make_vec`` (the batched vector env), and Kafka's and
    Cruse's robots on the body's continuous face as
    ``hexapod_envs/<Preset>PhysicsContinuousCentral-v0`` (less the preset's discrete-only
    options); idempotent."""
    for preset, spec in PRESETS.items():
        for body, (entry_point, vector_entry_point) in CENTRAL_ENTRY_POINTS.items():
            env_id = f"hexapod_envs/{preset}{body}Central-v0"
            if env_id not in gymnasium.registry:
                gymnasium.register(
                    id=env_id,
                    entry_point=entry_point,
                    vector_entry_point=vector_entry_point,
                    max_episode_steps=spec.max_cycles,
                    kwargs=dict(spec.kwargs),
                )
    for preset in CONTINUOUS_MODULES:
        spec, env_id = PRESETS[preset], f"hexapod_envs/{preset}{CONTINUOUS}Central-v0"
        if env_id not in gymnasium.registry:
            gymnasium.register(
                id=env_id,
                entry_point=CONTINUOUS_CENTRAL,
                max_episode_steps=spec.max_cycles,
                kwargs=spec.options(DISCRETE_ONLY),
            )
