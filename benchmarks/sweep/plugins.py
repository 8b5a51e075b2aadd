"""Finding learners and environments by name: the registries, or ``module:name`` for plug-ins.

A learner is a name in ``agents.registry.LEARNERS`` or ``"package.module:Class"``; an environment
is a preset name (``Kafka``), a PettingZoo id (``hexapod_envs/Kafka-v0``) or ``"module:id"``, the
module being imported first so that it registers the id (as Gymnasium's ``gym.make`` does). Both
resolve the same way in the sweep's process and in every worker, which is what lets a third-party
learner or env run in every benchmark.
"""

from __future__ import annotations

import importlib
import inspect
from typing import Any

BUDGETS = ("episodes", "steps", "generations")
"""Budget keywords of ``learn``: a learner gets every one it accepts."""

PETTINGZOO_NAMESPACE = "hexapod_envs"


def _import(module: str, what: str):
    try:
        return importlib.import_module(module)
    except ImportError as error:
        raise ValueError(f"{what}: cannot import module {module!r}: {error}") from None


def learner_names() -> list[str]:
    from agents.registry import LEARNERS

    return sorted(LEARNERS)


def resolve_learner(algo: str) -> type:
    """The learner class of a registry name or of ``"module:Class"``."""
    from agents.registry import LEARNERS, load_entry_point

    if ":" in algo:
        _import(algo.partition(":")[0], f"learner {algo!r}")  # a clear error if it cannot
        try:
            return load_entry_point(algo)
        except ValueError as error:
            raise ValueError(f"learner {algo!r}: {error}") from None
    if algo not in LEARNERS:
        raise ValueError(
            f"learner {algo!r}: not in the registry; the learners are {sorted(LEARNERS)} "
            "(or give 'module:Class')"
        )
    return LEARNERS[algo]


def budget_keywords(learner: type) -> set[str]:
    """The budget keywords (episodes, steps, generations) that ``learner.learn`` takes."""
    learn = getattr(learner, "learn", None)
    if learn is None:
        raise ValueError(f"learner {learner.__name__}: has no learn() method")
    return set(inspect.signature(learn).parameters) & set(BUDGETS)


def env_id(env: str) -> str:
    """The canonical id of a preset name, a PettingZoo id or ``"module:id"`` (checked to exist)."""
    import pettingzoo

    import hexapod_envs

    if env in hexapod_envs.PRESETS:
        return f"{PETTINGZOO_NAMESPACE}/{env}-v0"
    module, _, name = env.rpartition(":")
    if module:
        _import(module, f"env {env!r}")
    if name not in pettingzoo.parallel_registry:
        ours = sorted(i for i in pettingzoo.parallel_registry if i.startswith(PETTINGZOO_NAMESPACE))
        raise ValueError(
            f"env {env!r}: not a preset ({', '.join(hexapod_envs.PRESETS)}) nor a registered "
            f"PettingZoo parallel env id (e.g. {', '.join(ours)}); give 'module:id' to import the "
            "module that registers it"
        )
    return env


def make_env(env: str, options: dict[str, Any], **extra: Any):
    """The PettingZoo parallel env ``env`` (as :func:`env_id` takes it) with ``options``.

    A bad option (unknown, or a bad value) is a ``ValueError`` naming the env and the options.
    """
    import pettingzoo

    canonical = env_id(env)
    try:
        return pettingzoo.make("parallel", canonical.rpartition(":")[2], **options, **extra)
    except (TypeError, ValueError) as error:
        raise ValueError(f"env {canonical} with options {options}: {error}") from None


def hexapod_model(env):
    """The env's ``HexapodModel`` (None for an env that is not a hexapod)."""
    from hexapod_envs.model import HexapodModel

    model = getattr(getattr(env, "unwrapped", env), "model", None)
    return model if isinstance(model, HexapodModel) else None
