"""Learners by name, for the benchmarks: ``LEARNERS[name](env, share=..., seed=..., **kwargs)``.

The surface a learner offers (DESIGN 6), whatever its algorithm:

- ``__init__(env, *, share=None, seed=None, **hyperparameters)``: ``env`` a PettingZoo
  ``ParallelEnv`` (only its agents and spaces are read); ``share`` as
  :meth:`agents.layout.TableLayout.from_env`.
- ``act(observations, explore=True) -> actions`` (dicts keyed by agent).
- ``learn(env, episodes=None, steps=None, callbacks=None, progress_bar=False,
  reset_options=None) -> self``.
- ``greedy_controller() -> agents.controller.LookupTableController``.
- ``save(path)`` and the classmethod ``load(path, env)`` (no pickle).
- per-step learners also ``update(transition)`` (:class:`agents.base.Transition`).

A third-party learner registers itself from its own module; it need not derive from
:class:`agents.base.TabularLearner` (``tests/test_learners.py`` registers one that does not)::

    from agents.registry import register_learner

    class MyLearner:
        def __init__(self, env, *, share=None, seed=None, **hyperparameters): ...
        def act(self, observations, explore=True): ...
        def learn(self, env, episodes=None, steps=None, callbacks=None, progress_bar=False,
                  reset_options=None): ...
        def greedy_controller(self): ...
        def save(self, path): ...
        @classmethod
        def load(cls, path, env): ...

    register_learner("my_learner", MyLearner)
"""

from __future__ import annotations

import importlib
from collections.abc import Iterator, MutableMapping

from agents.ga import GeneticAlgorithm
from agents.q_learning import CooperativeQ, DistributedQ, HystereticQ, IndependentQ

SURFACE = ("act", "learn", "greedy_controller", "save", "load")
"""The methods :func:`register_learner` checks a class for."""


def load_entry_point(entry: str) -> type:
    """The class that an entry point ``"module:Class"`` names, its module imported."""
    module, _, attr = entry.partition(":")
    cls = getattr(importlib.import_module(module), attr, None)
    if not isinstance(cls, type):
        raise ValueError(f"module {module!r} has no class {attr!r}")
    return cls


def check_surface(cls: type) -> type:
    """``cls`` if it has every method of :data:`SURFACE`, else a ValueError."""
    missing = [method for method in SURFACE if not callable(getattr(cls, method, None))]
    if missing:
        raise ValueError(f"cls: {cls.__name__} lacks the learner methods {missing}")
    return cls


class LearnerRegistry(MutableMapping):
    """Learner name -> class, where a class may also be registered as a ``"module:Class"`` entry
    point (as Gymnasium's ``register`` takes one), imported the first time it is looked up.

    The DQN baselines are entry points: they import torch and Stable-Baselines3, seconds of start-up
    that every sweep worker and command would pay without ever running a DQN.
    """

    def __init__(self) -> None:
        self._entries: dict[str, type | str] = {}

    def entry(self, name: str) -> type | str | None:
        """What ``name`` was registered with (a class or an entry point), without importing."""
        return self._entries.get(name)

    def __getitem__(self, name: str) -> type:
        entry = self._entries[name]
        if isinstance(entry, str):
            entry = self._entries[name] = check_surface(load_entry_point(entry))
        return entry

    def __setitem__(self, name: str, cls: type | str) -> None:
        self._entries[name] = cls

    def __delitem__(self, name: str) -> None:
        del self._entries[name]

    def __iter__(self) -> Iterator[str]:
        return iter(self._entries)

    def __len__(self) -> int:
        return len(self._entries)


LEARNERS = LearnerRegistry()
"""Learner name -> class."""


def register_learner(name: str, cls: type | str, *, replace: bool = False) -> type | str:
    """Register ``cls`` under ``name`` (a new name unless ``replace``); returns ``cls``.

    ``cls`` is a class, or a ``"module:Class"`` entry point whose module is imported (and whose
    class is checked) the first time the name is looked up.
    """
    if not isinstance(name, str) or not name:
        raise ValueError(f"name: expected a non-empty string, got {name!r}")
    if isinstance(cls, str):
        if cls.count(":") != 1 or not all(cls.split(":")):
            raise ValueError(f"cls: expected a class or 'module:Class', got {cls!r}")
    elif isinstance(cls, type):
        check_surface(cls)
    else:
        raise ValueError(f"cls: expected a class or 'module:Class', got {cls!r}")
    existing = LEARNERS.entry(name)
    if existing is not None and existing != cls and not replace:
        registered = existing if isinstance(existing, str) else existing.__name__
        raise ValueError(
            f"name: {name!r} is already registered to {registered}; pass replace=True to replace it"
        )
    LEARNERS[name] = cls
    return cls


for _cls in (CooperativeQ, IndependentQ, DistributedQ, HystereticQ):
    register_learner(_cls.name, _cls)

TABULAR_LEARNERS = tuple(LEARNERS)
"""The names of the tabular Q-learners of this package."""

register_learner(GeneticAlgorithm.name, GeneticAlgorithm)
register_learner("central_dqn", "agents.dqn:CentralDQN")
register_learner("shared_dqn", "agents.dqn:SharedDQN")
