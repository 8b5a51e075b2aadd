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


class LearnerRegistry(MutableMapping):
    """Learner name -> class, where a class may also be registered as a ``"module:Class"`` entry
    point (as Gymnasium's ``register`` takes one), imported the first time it is looked up.

    The DQN baselines are entry points: they import torch and Stable-Baselines3, seconds of start-up
    that every sweep worker and command would pay without ever running a DQN.
    """

    def __init__(self) -> None:
        self._entries: dict[str, type | str] = {}

    def __getitem__(self, name: str) -> type:
        entry = self._entries[name]
        if isinstance(entry, str):
            module, _, attr = entry.partition(":")
            entry = getattr(importlib.import_module(module), attr)
            self._entries[name] = entry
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


def register_learner(name: str, cls: type, *, replace: bool = False) -> type:
    """Register ``cls`` under ``name`` (a new name unless ``replace``); returns ``cls``."""
    if not isinstance(name, str) or not name:
        raise ValueError(f"name: expected a non-empty string, got {name!r}")
    if not isinstance(cls, type):
        raise ValueError(f"cls: expected a class, got {cls!r}")
    missing = [method for method in SURFACE if not callable(getattr(cls, method, None))]
    if missing:
        raise ValueError(f"cls: {cls.__name__} lacks the learner methods {missing}")
    if name in LEARNERS and LEARNERS[name] is not cls and not replace:
        raise ValueError(
            f"name: {name!r} is already registered to {LEARNERS[name].__name__}; "
            "pass replace=True to replace it"
        )
    LEARNERS[name] = cls
    return cls


for _cls in (CooperativeQ, IndependentQ, DistributedQ, HystereticQ):
    register_learner(_cls.name, _cls)

TABULAR_LEARNERS = tuple(LEARNERS)
"""The names of the tabular Q-learners of this package."""

register_learner(GeneticAlgorithm.name, GeneticAlgorithm)
LEARNERS["central_dqn"] = "agents.dqn:CentralDQN"
LEARNERS["shared_dqn"] = "agents.dqn:SharedDQN"
