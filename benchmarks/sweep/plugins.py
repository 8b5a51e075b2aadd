"""Finding learners and environments by name: the registries, or ``module:name`` for plug-ins.

A learner is a name in ``agents.registry.LEARNERS`` or ``"package.module:Class"``; an environment
is a preset name (``Kafka``), a PettingZoo id (``hexapod_envs/Kafka-v0``) or ``"module:id"``, the
module being imported first so that it registers the id (as Gymnasium's ``gym.make`` does). Both
resolve the same way in the sweep's process and in every worker, which is what lets a third-party
learner or env run in every benchmark. Importing a module runs its code: only names the user gives
(on the command line or in a sweep file) are imported, never names read from a results or run file.
"""

from __future__ import annotations

import difflib
import importlib
import inspect
import warnings
from dataclasses import dataclass
from typing import Any

BUDGET_KEYWORDS = ("episodes", "steps", "generations")
"""Budget keywords of ``learn``: a learner gets every one it accepts."""

PETTINGZOO_NAMESPACE = "hexapod_envs"

RESERVED_OPTIONS = {
    "env": "the run's env variant",
    "seed": "the run's seed (each run's learner seed derives from it)",
}
"""Constructor keywords that a run sets itself, never a learner option."""


def import_module(module: str, what: str):
    """Import ``module`` (an absolute dotted name); ``ValueError`` naming ``what`` otherwise."""
    if not module or not all(part.isidentifier() for part in module.split(".")):
        raise ValueError(
            f"{what}: {module!r} is not a module name (expected dotted identifiers such as "
            "'mypackage.learners'; relative imports are not allowed)"
        )
    try:
        return importlib.import_module(module)
    except Exception as error:  # a user's module may raise anything at import
        raise ValueError(
            f"{what}: cannot import module {module!r}: {type(error).__name__}: {error}"
        ) from None


def resolve_learner(algo: str) -> type:
    """Return the learner class of a registry name or of ``"module:Class"`` (whose module is
    imported)."""
    from agents.registry import LEARNERS, load_entry_point

    if ":" in algo:
        import_module(algo.partition(":")[0], f"learner {algo!r}")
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
    """Return the budget keywords (episodes, steps, generations) that ``learner.learn`` takes."""
    learn = getattr(learner, "learn", None)
    if learn is None:
        raise ValueError(f"learner {learner.__name__}: has no learn() method")
    return set(inspect.signature(learn).parameters) & set(BUDGET_KEYWORDS)


def learner_budgets() -> dict[str, list[str] | str]:
    """Return every registered learner's name -> the budget keywords its ``learn`` takes, or why it
    cannot be loaded (this imports every learner, the DQN baselines' torch too); a learner that
    cannot be loaded is also a :class:`~agents.registry.PluginWarning` naming it."""
    from agents.registry import LEARNERS, PluginWarning

    budgets: dict[str, list[str] | str] = {}
    for name in sorted(LEARNERS):
        try:
            budgets[name] = sorted(budget_keywords(LEARNERS[name]))
        except ValueError as error:
            budgets[name] = "cannot be loaded (see the warning)"
            warnings.warn(f"{error}; the other learners work", PluginWarning, stacklevel=2)
    return budgets


@dataclass(frozen=True)
class Keywords:
    """The keyword arguments a learner's constructor declares, ``env`` and ``seed`` aside."""

    defaults: dict[str, Any]
    """Name -> default (``inspect.Parameter.empty`` for a required one)."""
    complete: bool
    """False when a ``**kwargs`` leads to no declared signature (the learner may take others)."""


def learner_keywords(learner: type) -> Keywords:
    """Return the keywords of ``learner(env, ...)``: its ``__init__``'s, and where that passes
    ``**kwargs`` on, those of the next ``__init__`` up the class hierarchy, and so on."""
    defaults: dict[str, Any] = {}
    named = (inspect.Parameter.POSITIONAL_OR_KEYWORD, inspect.Parameter.KEYWORD_ONLY)
    for cls in learner.__mro__:
        init = cls.__dict__.get("__init__")
        if init is None:
            continue
        if cls is object:
            break
        parameters = list(inspect.signature(init).parameters.values())[1:]  # self
        for p in parameters:
            if p.kind in named and p.name not in RESERVED_OPTIONS:
                defaults.setdefault(p.name, p.default)
        if not any(p.kind is inspect.Parameter.VAR_KEYWORD for p in parameters):
            return Keywords(defaults, complete=True)
    return Keywords(defaults, complete=False)


JSON_SCALARS = (type(None), bool, int, float, str)


def resolved_options(learner: type, options: dict[str, Any]) -> dict[str, Any]:
    """Return the hyperparameters a run of ``learner`` with ``options`` has, as its spec holds them:
    ``options`` with every declared keyword's default filled in (those JSON holds: numbers, strings,
    booleans, None; a default object such as a schedule is held only when given), and a number of a
    parameter whose default is a float made a float (``1`` -> ``1.0``), of an int parameter an
    integral float made an int (``2.0`` -> ``2``). Sorted by name."""
    defaults = learner_keywords(learner).defaults
    resolved = {
        name: default
        for name, default in defaults.items()
        if default is not inspect.Parameter.empty and type(default) in JSON_SCALARS
    }
    for name, value in options.items():
        default = defaults.get(name)
        if type(default) is float and type(value) is int:
            value = float(value)
        elif type(default) is int and type(value) is float and value.is_integer():
            value = int(value)
        resolved[name] = value
    return dict(sorted(resolved.items()))


def make_learner(algo: str, env, seed: int, options: dict[str, Any]):
    """Return ``resolve_learner(algo)(env, seed=seed, **options)``; an option the constructor
    refuses is a ``ValueError`` naming the learner, the option, the options it takes and the
    closest."""
    for name, meaning in RESERVED_OPTIONS.items():
        if name in options:
            raise ValueError(f"learner {algo!r}: {name!r} is {meaning}, not a learner option")
    cls = resolve_learner(algo)
    try:
        return cls(env, seed=seed, **options)
    except TypeError as error:
        raise ValueError(option_error(algo, cls, options, error)) from None


def option_error(algo: str, cls: type, options: dict[str, Any], error: Exception) -> str:
    """Return the message for ``cls`` refusing ``options`` with ``error``: the options it does not
    declare, each with the closest it does, and those it takes."""
    keywords = learner_keywords(cls)
    takes = sorted(keywords.defaults)
    unknown = [name for name in options if name not in keywords.defaults]
    if not unknown or not keywords.complete:
        return f"learner {algo!r}: {error}"
    parts = []
    for name in unknown:
        close = difflib.get_close_matches(name, takes, n=1)
        parts.append(f"{name!r}" + (f" (did you mean {close[0]!r}?)" if close else ""))
    return f"learner {algo!r}: no option {', '.join(parts)}; its options are {takes}"


def greedy_controller(algo: str, learner, env):
    """Return ``learner.greedy_controller()``, checked: a ``LookupTableController`` whose agents and
    table sizes are ``env``'s (the layout the benchmarks walk it on).

    Raises:
        ValueError: naming the learner and what it handed back that is wrong.
    """
    from agents.controller import LookupTableController
    from agents.layout import TableLayout

    controller = learner.greedy_controller()
    if not isinstance(controller, LookupTableController):
        raise ValueError(
            f"learner {algo!r}: greedy_controller() returned a {type(controller).__name__}, "
            "expected an agents.controller.LookupTableController"
        )
    want, got = TableLayout.from_env(env), controller.layout
    if got.agents != want.agents:
        raise ValueError(
            f"learner {algo!r}: greedy_controller() is for agents {list(got.agents)}, the env's "
            f"are {list(want.agents)}"
        )
    for agent in want.agents:
        shape = got.table_shape(got.groups[agent])
        if shape != want.table_shape(agent):
            raise ValueError(
                f"learner {algo!r}: greedy_controller()'s table of {agent} is {shape[0]} "
                f"observations x {shape[1]} actions, the env's {agent} has "
                f"{' x '.join(map(str, want.table_shape(agent)))}"
            )
    return controller


def shares_no_tables_by_default(learner: type) -> bool:
    """Whether ``learner`` is a tabular learner whose ``share`` defaults to one table per agent
    (where the hexapod's legs could share a table per role, as the paper's do)."""
    from agents.base import TabularLearner

    defaults = learner_keywords(learner).defaults
    return issubclass(learner, TabularLearner) and "share" in defaults and defaults["share"] is None


def env_id(env: str, imports: bool = True) -> str:
    """Return the canonical id of a preset name (``Kafka``), a short name of the package's
    registered envs (``KafkaPhysics``: ``hexapod_envs/KafkaPhysics-v0``), a PettingZoo id or
    ``"module:id"`` (checked to exist).

    ``imports=False`` (for a name read from a file) refuses ``"module:id"`` rather than import the
    module.
    """
    import pettingzoo

    import hexapod_envs

    if not isinstance(env, str) or not env:
        raise ValueError(f"env: expected a preset name or an env id, got {env!r}")
    short = f"{PETTINGZOO_NAMESPACE}/{env}-v0"
    if env in hexapod_envs.PRESETS or short in pettingzoo.parallel_registry:
        return short  # a preset, or a registered name of ours (KafkaPhysics)
    module, _, name = env.rpartition(":")
    if module and not imports:
        raise ValueError(
            f"env {env!r}: names module {module!r}, which a name read from a file never imports "
            f"(importing runs the module's code); give --env {env} to import it"
        )
    if module:
        import_module(module, f"env {env!r}")
    if name not in pettingzoo.parallel_registry:
        prefix = f"{PETTINGZOO_NAMESPACE}/"
        ours = [i for i in pettingzoo.parallel_registry if i.startswith(prefix)]
        bodies = [i.removeprefix(prefix).removesuffix("-v0") for i in ours if "Physics" in i]
        raise ValueError(
            f"env {env!r}: not a preset ({', '.join(hexapod_envs.PRESETS)}), a preset's MuJoCo "
            f"body ({', '.join(bodies)}) nor a registered PettingZoo parallel env id (e.g. "
            f"{', '.join(ours)}); give 'module:id' to import the module that registers it"
        )
    return env


def make_env(env: str, options: dict[str, Any], **extra: Any):
    """Return the PettingZoo parallel env ``env`` (as :func:`env_id` takes it) with ``options``.

    A bad option (unknown, or a bad value) is a ``ValueError`` naming the env and the options.
    """
    import pettingzoo

    canonical = env_id(env)
    try:
        return pettingzoo.make("parallel", canonical.rpartition(":")[2], **options, **extra)
    except (TypeError, ValueError) as error:
        raise ValueError(f"env {canonical} with options {options}: {error}") from None


def hexapod_model_or_none(env):
    """Return the env's ``HexapodModel``, or None for an env that is not a hexapod."""
    from hexapod_envs.model import HexapodModel

    model = getattr(getattr(env, "unwrapped", env), "model", None)
    return model if isinstance(model, HexapodModel) else None
