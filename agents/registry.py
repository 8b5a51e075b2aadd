"""Learners by name, for the benchmarks: ``LEARNERS[name](env, share=..., seed=..., **kwargs)``.

The surface a learner offers (:class:`Learner`), whatever its algorithm:

- ``__init__(env, *, share=None, seed=None, **hyperparameters)``: ``env`` a PettingZoo
  ``ParallelEnv`` (only its agents and spaces are read); ``share`` as
  :meth:`agents.layout.TableLayout.from_env`.
- ``act(observations, explore=True) -> actions`` (dicts keyed by agent).
- ``learn(env, episodes=None, steps=None, callbacks=None, progress_bar=False,
  reset_options=None) -> self`` (the budget keywords it takes among episodes, steps and
  generations are the ones the benchmarks give it).
- ``greedy_controller() -> agents.controller.LookupTableController``.
- ``save(path)`` and the classmethod ``load(path, env)`` (no pickle).

A tabular rule is simplest written as a subclass of :class:`agents.base.TabularLearner` (it then
also batches over seeds, :func:`agents.batched.learn_seeds`). A learner becomes a name
everywhere (``hexapod train --algo NAME``, ``hexapod sweep --algo NAME``, learner options keyed by
NAME, reports) in one of three ways:

- its distribution declares it as an entry point, found when the registry is first read and
  imported only when the name is looked up::

      [project.entry-points."hexapod_gaits.learners"]
      fmq = "mypkg.fmq:FMQ"

- its module registers it: ``register_learner("fmq", FMQ)`` (or ``"mypkg.fmq:FMQ"``, imported at
  its first lookup);
- the benchmarks take ``"mypkg.fmq:FMQ"`` wherever they take a learner name.
"""

from __future__ import annotations

import importlib
import warnings
from collections.abc import Iterator, MutableMapping
from importlib.metadata import entry_points
from pathlib import Path
from typing import Any, Protocol, runtime_checkable

from agents.controller import LookupTableController
from hexapod_envs import validation as check

ENTRY_POINT_GROUP = "hexapod_gaits.learners"
"""The entry-point group an installed distribution declares its learners in::

    [project.entry-points."hexapod_gaits.learners"]
    fmq = "mypkg.fmq:FMQ"
"""


@runtime_checkable
class Learner(Protocol):
    """Describe what a learner is: the surface every benchmark uses (see the module docstring)."""

    def act(self, observations: dict, explore: bool = True) -> dict: ...

    def learn(self, env: Any, *args: Any, **kwargs: Any) -> Any: ...

    def greedy_controller(self) -> LookupTableController: ...

    def save(self, path: str | Path) -> None: ...

    @classmethod
    def load(cls, path: str | Path, env: Any) -> Any: ...


SURFACE = ("act", "learn", "greedy_controller", "save", "load")
"""The methods of :class:`Learner`, which :func:`register_learner` checks a class for."""


class PluginWarning(UserWarning):
    """An installed learner plug-in that cannot be loaded, or that is named like a built-in."""


def load_entry_point(entry: str) -> type:
    """Import the module of an entry point ``"module:Class"`` and return the class it names.

    Raises:
        ValueError: a relative module name; a module that cannot be imported or raises when
            imported (the message names the entry point and the error); or a module without that
            class.
    """
    module, _, attr = entry.partition(":")
    if module.startswith("."):
        raise ValueError(f"module {module!r}: a relative module name; give the absolute one")
    try:
        imported = importlib.import_module(module)
    except Exception as error:  # a plug-in's module may raise anything at import
        raise ValueError(
            f"{entry}: its module cannot be imported: {type(error).__name__}: {error}"
        ) from None
    cls = getattr(imported, attr, None)
    if not isinstance(cls, type):
        raise ValueError(f"module {module!r} has no class {attr!r}")
    return cls


def check_surface(cls: type) -> type:
    """Return ``cls`` if it has every method of :class:`Learner`.

    Raises:
        ValueError: naming the methods it lacks.
    """
    missing = [method for method in SURFACE if not callable(getattr(cls, method, None))]
    if missing:
        raise ValueError(f"cls: {cls.__name__} lacks the learner methods {missing}")
    return cls


class LearnerRegistry(MutableMapping):
    """Map learner names to classes, where a class may also be registered as a
    ``"module:Class"`` entry point (as Gymnasium's ``register`` takes one), imported the first
    time it is looked up.

    The learners that installed distributions declare in the :data:`ENTRY_POINT_GROUP` entry
    points join the registry the first time it is read (names registered here first win), and
    are imported only when looked up. The DQN baselines are entry points too: they import torch
    and Stable-Baselines3, seconds of start-up that every sweep worker and command would pay
    without ever running a DQN.
    """

    def __init__(self) -> None:
        self._entries: dict[str, type | str] = {}
        self._discovered = False

    def _discover(self) -> None:
        """Add the installed distributions' entry points; one named like a learner registered
        before is left out with a :class:`PluginWarning`."""
        if not self._discovered:
            self._discovered = True
            for point in entry_points(group=ENTRY_POINT_GROUP):
                if point.name in self._entries:
                    if self._entries[point.name] != point.value:
                        warnings.warn(
                            f"learner plug-in {point.name!r} ({point.value}) is named like the "
                            f"learner registered before it; {point.name!r} stays that one",
                            PluginWarning,
                            stacklevel=2,
                        )
                    continue
                self._entries[point.name] = point.value

    def entry(self, name: str) -> type | str | None:
        """Return what ``name`` was registered with (a class or an entry point), without
        importing."""
        self._discover()
        return self._entries.get(name)

    def registered(self, name: str) -> type | str | None:
        """Return what ``name`` is registered with so far, without reading the installed
        distributions' entry points (so that a name registered before they are read wins)."""
        return self._entries.get(name)

    def __getitem__(self, name: str) -> type:
        """Return the class of ``name``, imported if it is an entry point; a ``KeyError`` for a
        name not registered, a ``ValueError`` naming the learner for one that cannot be loaded."""
        self._discover()
        entry = self._entries[name]
        if isinstance(entry, str):
            try:
                entry = check_surface(load_entry_point(entry))
            except ValueError as error:
                raise ValueError(f"learner {name!r}: {error}") from None
            self._entries[name] = entry
        return entry

    def __setitem__(self, name: str, cls: type | str) -> None:
        self._entries[name] = cls

    def __delitem__(self, name: str) -> None:
        del self._entries[name]

    def __iter__(self) -> Iterator[str]:
        self._discover()
        return iter(self._entries)

    def __len__(self) -> int:
        self._discover()
        return len(self._entries)

    def snapshot(self) -> dict[str, type | str]:
        """Return every entry (name -> class or entry point), to restore with :meth:`restore`."""
        self._discover()
        return dict(self._entries)

    def restore(self, entries: dict[str, type | str]) -> None:
        """Put back the entries of a :meth:`snapshot` (tests that register learners use it)."""
        self._entries = dict(entries)


LEARNERS = LearnerRegistry()
"""Learner name -> class."""


def register_learner(name: str, cls: type | str, *, replace: bool = False) -> type | str:
    """Register ``cls`` under ``name`` (a new name unless ``replace``); returns ``cls``.

    ``cls`` is a class, or a ``"module:Class"`` entry point whose module is imported (and whose
    class is checked) the first time the name is looked up.
    """
    check.text("name", name)
    if isinstance(cls, str):
        if cls.count(":") != 1 or not all(cls.split(":")) or cls.startswith("."):
            raise ValueError(f"cls: expected a class or 'module:Class', got {cls!r}")
    elif isinstance(cls, type):
        check_surface(cls)
    else:
        raise ValueError(f"cls: expected a class or 'module:Class', got {cls!r}")
    existing = LEARNERS.registered(name)
    if existing is not None and existing != cls and not replace:
        registered = existing if isinstance(existing, str) else existing.__name__
        raise ValueError(
            f"name: {name!r} is already registered to {registered}; pass replace=True to replace it"
        )
    LEARNERS[name] = cls
    return cls


TABULAR_LEARNERS = (
    "cooperative_q",
    "independent_q",
    "distributed_q",
    "hysteretic_q",
    "fmq",
    "lenient_q",
)
"""The names of the tabular Q-learners of this package (the paper's first)."""

BUILT_IN = {
    "cooperative_q": "agents.q_learning:CooperativeQ",
    "independent_q": "agents.q_learning:IndependentQ",
    "distributed_q": "agents.q_learning:DistributedQ",
    "hysteretic_q": "agents.q_learning:HystereticQ",
    "fmq": "agents.fmq:FMQ",
    "lenient_q": "agents.lenient_q:LenientQ",
    "ga": "agents.ga:GeneticAlgorithm",
    "central_dqn": "agents.dqn:CentralDQN",
    "shared_dqn": "agents.dqn:SharedDQN",
    "shared_ppo": "agents.ppo:SharedPPO",
    "central_ppo": "agents.ppo:CentralPPO",
}
"""The learners of this package (what the reproduction runs unless told to run more), as entry
points: the registry imports no learner module (so that the learners' base class may look a saved
learner's class up here), each is imported the first time its name is looked up."""

for _name, _entry in BUILT_IN.items():
    register_learner(_name, _entry)
