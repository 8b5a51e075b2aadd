"""The base class of the tabular learners: subclass it, write the update, get the rest.

A tabular rule is one small class::

    class MyQ(TabularLearner):
        name = "my_q"                               # its name in files and registries
        hyperparameter_names = ("gamma", "alpha")   # saved with the learner

        def __init__(self, env, *, alpha=0.1, **kwargs):
            self.alpha = alpha                      # validate it (hexapod_envs.validation)
            super().__init__(env, **kwargs)

        def initial_arrays(self):                   # the learned arrays before any update
            return {"q": self.value_array(0.0)}

        def update_batch(self, arrays, batch):      # the rule, for a batch of transitions
            q = arrays["q"].ravel()
            at = batch.cells(arrays["q"])
            q[at] += self.alpha * (batch.rewards + self.bootstrap(arrays["q"], batch) - q[at])

and gets ``learn`` (exploration schedules, callbacks, a progress bar), ``act``, ``update``,
``greedy_controller``, ``save`` / ``load`` and :func:`agents.batched.learn_seeds` (many seeds in
one batch) from this class.

The semantics every learner shares:

- Tables: one per agent, or shared (``share``); every learned array stacks them along its rows
  (:class:`~agents.layout.TableLayout`), padded to the widest action space; padding cells of a
  :meth:`value_array` hold ``-inf`` so that ``max`` / ``argmax`` over a row see real actions only.
- Greedy actions break ties by the lowest action index, so ``act(obs, explore=False)`` and
  ``greedy_controller()`` are deterministic and agree.
- Exploration is epsilon-greedy per agent: each agent independently takes a uniformly random
  action with probability ``p_explore = exploration(progress)``, ``progress`` being the elapsed
  fraction of the current ``learn()`` budget.
- An update never bootstraps through a real termination and always bootstraps through a
  truncation (a time limit is not the end of the task).
- Agents that share a table are updated one after the other, in agent order: each update reads
  the table as the previous agent left it (:func:`agents.training.update_step` runs the rounds).
- ``learn()`` resets the env with a seed drawn from the learner's generator for every episode
  (:mod:`agents.training`), so a run is determined by the learner's seed, and a saved learner
  continues exactly as the original.
"""

from __future__ import annotations

import copy
import functools
import io
import json
from abc import ABC, abstractmethod
from collections.abc import Mapping
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from agents.callbacks import Callback
from agents.controller import LookupTableController
from agents.episodes import Episode, Transition, run_episode, transition_arrays
from agents.layout import TableLayout, check_env_matches
from agents.schedules import LinearSchedule, Schedule, schedule_from_dict
from agents.training import (
    Budget,
    EnvEpisodes,
    Runs,
    TransitionBatch,
    callback_of,
    cells,
    epsilon_greedy,
    learn_runs,
    update_step,
)
from hexapod_envs import validation as check
from hexapod_envs.files import NpzEntries, load_npz, write_atomically

FORMAT = "hexapod-gaits/tabular-learner"
FORMAT_VERSION = 1

__all__ = [
    "Budget",
    "Episode",
    "TabularLearner",
    "Transition",
    "TransitionBatch",
    "cells",
    "row_argmax",
    "row_max",
    "run_episode",
]


def _two_columns(values: np.ndarray, rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``values[rows, 0]`` and ``values[rows, 1]`` of float64 ``values [n, 2]``, gathered as one
    16-byte item per row (seen as a complex number, whose bytes a gather copies as they are)."""
    pairs = np.ascontiguousarray(values).view(np.complex128)[:, 0][rows]
    return pairs.real, pairs.imag


def row_max(values: np.ndarray, rows: np.ndarray) -> np.ndarray:
    """Return ``values[rows].max(axis=-1)`` of a table ``values [n, k]``, bit for bit (signed zeros
    and NaN included), for ``rows`` of any shape; fast for float64 rows of two values (the cyclic
    basis), where numpy would reduce a short axis row by row."""
    if values.shape[-1] != 2 or values.dtype != np.float64:
        return values.take(rows, axis=0).max(axis=-1)
    return np.maximum(*_two_columns(values, rows))  # np.max is np.maximum.reduce


def row_argmax(values: np.ndarray, rows: np.ndarray) -> np.ndarray:
    """Return ``np.argmax(values[rows], axis=-1)`` (the first maximum; a NaN counts as the maximum),
    fast for rows of two values as :func:`row_max`."""
    if values.shape[-1] != 2 or values.dtype != np.float64:
        return np.argmax(values.take(rows, axis=0), axis=-1)
    a, b = _two_columns(values, rows)
    return (~np.isnan(a) & ((b > a) | np.isnan(b))).astype(np.int64)


class TabularLearner(ABC):
    """Learn lookup tables by the update rule a subclass writes.

    The module docstring says what a subclass writes and the semantics it gets.

    Args:
        env: a PettingZoo ParallelEnv with Discrete / MultiDiscrete spaces; only its agents and
            spaces are read here (``learn`` takes the env to learn on).
        share: None (a table per agent), ``"roles"`` (the env's ``roles``: the paper's
            ``Q_f, Q_c, Q_r``) or a mapping agent -> table key.
        gamma: discount, in ``[0, 1)``.
        exploration: the ``p_explore`` schedule (:mod:`agents.schedules`); default the paper's
            linear decay from 1 to 0 over each ``learn()`` budget.
        seed: seeds the learner's generator (exploration and the env seeds of ``learn``).

    Attributes:
        layout: the :class:`~agents.layout.TableLayout` (tables, their rows and the agents).
        arrays: name -> learned array (``[layout.n_rows, layout.n_columns]`` or
            ``[layout.n_rows]``), as :meth:`initial_arrays` makes them and updates change them.
        scalars: name -> learned number that is not a table (:meth:`initial_scalars`).
        num_timesteps, num_episodes: steps and finished episodes learned from, over every call.
        budget: the :class:`~agents.training.Budget` of the current (or last) ``learn()``.
        rng: the learner's generator.
    """

    name: ClassVar[str] = "tabular"
    """The learner's name (in saved files and the registry)."""
    hyperparameter_names: ClassVar[tuple[str, ...]] = ("gamma",)
    """The constructor's keyword arguments that :meth:`save` records and :meth:`load` passes."""

    def __init__(
        self,
        env,
        *,
        share: str | Mapping[str, str] | None = None,
        gamma: float = 0.9,
        exploration: Schedule | None = None,
        seed: int | None = None,
    ) -> None:
        self.gamma = check.number("gamma", gamma, 0.0, 1.0, high_open=True)
        if exploration is None:
            exploration = LinearSchedule()
        if not isinstance(exploration, Schedule):
            raise ValueError(
                f"exploration: expected a Schedule (agents.schedules), got {exploration!r}"
            )
        self.exploration = exploration
        seed = check.seed("seed", seed)
        self.layout = TableLayout.from_env(env, share)
        self._start_fresh(seed)

    def _start_fresh(self, seed: int | None) -> None:
        """Seed the generator, and set the tables and counters to their state before learning."""
        self.seed = seed
        self.rng = np.random.default_rng(seed)
        self.arrays: dict[str, np.ndarray] = self.initial_arrays()
        self.scalars: dict[str, float] = self.initial_scalars()
        self.num_timesteps = 0
        self.num_episodes = 0
        self.budget = Budget("steps", 1)

    def reseeded(self, seed: int | None) -> TabularLearner:
        """Make a new learner, as the constructor makes it with this one's env, ``share`` and
        hyperparameters, seeded ``seed`` (nothing learned), without laying out its tables again
        (the two share their layout, which is never changed)."""
        learner = copy.copy(self)
        learner._start_fresh(check.seed("seed", seed))
        return learner

    # -- what a subclass writes ------------------------------------------------------------------
    @abstractmethod
    def initial_arrays(self) -> dict[str, np.ndarray]:
        """Return the learned arrays before any update, by name: ``[n_rows, n_columns]`` tables (see
        :meth:`value_array`) or ``[n_rows]`` per-observation arrays. ``"q"`` is the one
        :meth:`greedy_actions` reads by default."""

    def initial_scalars(self) -> dict[str, float]:
        """Return the learned numbers that are not tables, by name (none by default)."""
        return {}

    @abstractmethod
    def update_batch(self, arrays: dict[str, np.ndarray], batch: TransitionBatch) -> None:
        """Apply the update rule to a batch of transitions, in place.

        Args:
            arrays: every learned array by name, stacked over the runs learned together: those of
                :meth:`initial_arrays` as ``[n_rows * n_runs, ...]`` (row ``r`` of run ``i`` at
                ``r * n_runs + i``; one run: exactly ``self.arrays``) and those of
                :meth:`initial_scalars` as ``[n_runs]`` arrays (index them with ``batch.runs``).
            batch: the transitions (:class:`TransitionBatch`); no two of them touch the same row.

        Read hyperparameters from ``self``; keep every learned quantity in ``arrays``, so that
        one learner object updates the arrays of many runs.
        """

    def greedy_actions(self, arrays: dict[str, np.ndarray], rows: np.ndarray) -> np.ndarray:
        """Return the greedy action of each stacked row (any shape): the first maximum of ``q``."""
        return row_argmax(arrays["q"], rows)

    def hyperparameters(self) -> dict[str, Any]:
        """Return the hyperparameters :meth:`save` records, by name."""
        return {name: getattr(self, name) for name in self.hyperparameter_names}

    # -- helpers for update rules ----------------------------------------------------------------
    def value_array(self, fill: float) -> np.ndarray:
        """Make a ``[n_rows, n_columns]`` value array: ``fill`` on real actions, ``-inf`` on
        padding."""
        return np.where(self.layout.valid, float(fill), -np.inf)

    def bootstrap(
        self, values: np.ndarray, batch: TransitionBatch, floor: float | np.ndarray = -np.inf
    ) -> np.ndarray:
        """Return ``[B]`` ``gamma * max(max_a' values[next_row, a'], floor)``, 0 where terminal.

        ``floor``: a number, or one per transition.
        """
        terminal, next_rows = batch.terminal, batch.next_rows
        if self.gamma > 0 and not terminal.any():  # the common case, without masks
            return self._discounted_best(values, next_rows, floor)
        out = np.zeros(next_rows.size)
        live = ~terminal
        if self.gamma > 0 and live.any():
            floor = floor[live] if isinstance(floor, np.ndarray) else floor
            out[live] = self._discounted_best(values, next_rows[live], floor)
        return out

    def _discounted_best(
        self, values: np.ndarray, rows: np.ndarray, floor: float | np.ndarray
    ) -> np.ndarray:
        best = row_max(values, rows)
        if isinstance(floor, np.ndarray) or floor > -np.inf:  # a floor of -inf changes no bit
            best = np.maximum(best, floor)
        return self.gamma * best

    # -- tables ----------------------------------------------------------------------------------
    def tables(self, name: str = "q") -> dict[str, np.ndarray]:
        """Return views of one learned array per table key: ``[n_obs, n_actions]`` (or ``[n_obs]``).

        Raises:
            ValueError: ``name`` is not a learned array.
        """
        if name not in self.arrays:
            raise ValueError(f"name: expected one of {sorted(self.arrays)}, got {name!r}")
        array = self.arrays[name]
        views = {}
        for key, start in self.layout.table_start.items():
            n_obs, n_actions = self.layout.table_shape(key)
            rows = array[start : start + n_obs]
            views[key] = rows[:, :n_actions] if array.ndim == 2 else rows
        return views

    @property
    def q(self) -> dict[str, np.ndarray]:
        """Return the Q tables, one ``[n_obs, n_actions]`` view per table key."""
        return self.tables("q")

    def greedy_controller(self) -> LookupTableController:
        """Return the greedy policy as a lookup-table (cellular automaton) controller."""
        layout = self.layout
        return LookupTableController(
            layout,
            {
                key: self.greedy_actions(self.arrays, start + np.arange(layout.table_shape(key)[0]))
                for key, start in layout.table_start.items()
            },
        )

    # -- acting ----------------------------------------------------------------------------------
    @property
    def p_explore(self) -> float:
        """Return the exploration probability now (at the current point of the current budget)."""
        return self.exploration(self.budget.progress)

    def act(self, observations: Mapping, explore: bool = True) -> dict:
        """Choose epsilon-greedy actions (``explore=True``) or greedy ones, for the agents
        observed. Exploring draws ``rng.random((2, n))`` for the ``n`` agents observed (whether
        each explores, and which action it takes if so); greedy actions draw nothing."""
        agents, index = self.layout.agents_in(observations, "observations")
        flat = self.layout.flat(agents, observations, "observations", "observations")
        actions = self.greedy_actions(self.arrays, self.layout.agent_start[index] + flat)
        if explore:
            draw = self.rng.random((2, index.size))
            n_actions = self.layout.agent_n_actions[index]
            actions = epsilon_greedy(actions, draw[0], draw[1], n_actions, self.p_explore)
        spaces = self.layout.actions
        return {a: spaces[a].value(x) for a, x in zip(agents, actions.tolist(), strict=True)}

    # -- learning --------------------------------------------------------------------------------
    def update(self, transition: Transition) -> None:
        """Learn from one joint transition (of the agents that acted in it)."""
        layout = self.layout
        agents, index = layout.agents_in(transition.actions, "actions")
        next_flat, reward, terminal = transition_arrays(layout, agents, transition)
        observed = {a: transition.observations[a] for a in agents}
        start = layout.agent_start[index]
        rows = start + layout.flat(agents, observed, "transition.observations", "observations")
        actions = layout.flat(agents, transition.actions, "transition.actions", "actions")
        next_rows = start + next_flat
        runs = Runs([self])
        update_step(
            self,
            runs.arrays,
            index,
            rows[:, None],
            actions[:, None],
            reward[:, None],
            next_rows[:, None],
            terminal[:, None],
        )
        runs.sync_scalars()

    def learn(
        self,
        env,
        episodes: int | None = None,
        steps: int | None = None,
        callbacks: Callback | list[Callback] | None = None,
        progress_bar: bool = False,
        reset_options: dict | None = None,
    ) -> TabularLearner:
        """Learn on ``env`` for ``episodes`` episodes or ``steps`` environment steps (exactly one).

        Each episode resets the env with a seed drawn from the learner's generator (and
        ``reset_options``), acts epsilon-greedily, and updates after every step. Training stops
        early when a callback returns False. The exploration schedule spans this budget.
        """
        check_env_matches(self.layout, env)
        budget = Budget.of(episodes, steps)
        callback = callback_of(callbacks, progress_bar)
        learn_runs(Runs([self]), EnvEpisodes(env, self.layout, reset_options), budget, callback)
        return self

    # -- save / load -----------------------------------------------------------------------------
    def _metadata(self) -> dict[str, Any]:
        return {
            "format": FORMAT,
            "version": FORMAT_VERSION,
            "learner": self.name,
            "hyperparameters": self.hyperparameters(),
            "exploration": self.exploration.to_dict(),
            "seed": self.seed,
            "agents": list(self.layout.agents),
            "groups": dict(self.layout.groups),
            "tables": {key: list(self.layout.table_shape(key)) for key in self.layout.tables},
            "num_timesteps": self.num_timesteps,
            "num_episodes": self.num_episodes,
            "budget": self.budget.to_saved(),
            "scalars": self.scalars,
            "rng": self.rng.bit_generator.state,
        }

    def save(self, path: str | Path) -> None:
        """Write the learner (arrays, hyperparameters, counters, generator state) as ``.npz``."""
        buffer = io.BytesIO()
        np.savez(buffer, metadata=np.array(json.dumps(self._metadata())), **self.arrays)
        write_atomically(path, lambda file: file.write(buffer.getvalue()))

    @classmethod
    def load(cls, path: str | Path, env) -> TabularLearner:
        """Read a learner written by :meth:`save`, for ``env`` (whose spaces it must fit).

        Called on :class:`TabularLearner` itself, the learner's class is looked up in
        :data:`agents.registry.LEARNERS` by the saved name. Whatever is wrong with the file is a
        ValueError naming it.
        """
        build = functools.partial(cls._from_saved, env=env)
        return load_npz(path, "metadata", "a tabular learner file", (FORMAT, FORMAT_VERSION), build)

    @classmethod
    def _from_saved(cls, meta: dict, entries: NpzEntries, env) -> TabularLearner:
        learner_cls = cls
        if cls is TabularLearner:
            from agents.registry import LEARNERS

            learner_cls = LEARNERS.get(meta["learner"])
        if learner_cls is None or learner_cls.name != meta["learner"]:
            raise ValueError(f"holds a {meta['learner']!r} learner, not a {cls.name!r}")
        if not isinstance(meta["groups"], dict):
            raise ValueError(f"groups: expected agent -> table key, got {meta['groups']!r:.80}")
        hyperparameters = check.keys(
            "hyperparameters", meta["hyperparameters"], learner_cls.hyperparameter_names
        )
        learner = learner_cls(
            env,
            share=meta["groups"],
            exploration=schedule_from_dict(meta["exploration"]),
            seed=meta["seed"],
            **hyperparameters,
        )
        layout = learner.layout
        saved = {key: tuple(shape) for key, shape in meta["tables"].items()}
        shapes = {key: layout.table_shape(key) for key in layout.tables}
        if list(layout.agents) != meta["agents"] or saved != shapes:
            raise ValueError(
                f"saved for agents {meta['agents']} with tables {saved}; the env gives "
                f"{list(layout.agents)} with {shapes}"
            )
        arrays = {
            key: entries.read(key, initial.shape, initial.dtype)
            for key, initial in learner.arrays.items()
        }
        for key, array in arrays.items():
            initial = learner.arrays[key]
            if array.dtype.kind == "f" and not np.all(
                np.isfinite(array) | (np.isneginf(array) & np.isneginf(initial))
            ):
                raise ValueError(
                    f"entry {key!r}: holds NaN or infinite values (-inf only where the learner "
                    "starts with it: no estimate yet)"
                )
        scalars = meta["scalars"]
        if not isinstance(scalars, dict) or set(scalars) != set(learner.scalars):
            raise ValueError(f"scalars {scalars!r} do not fit the learner")
        learner.arrays = arrays
        learner.scalars = {
            key: check.number(f"scalars.{key}", value, infinite=True)
            for key, value in scalars.items()
        }
        learner.num_timesteps = check.integer("num_timesteps", meta["num_timesteps"], 0)
        learner.num_episodes = check.integer("num_episodes", meta["num_episodes"], 0)
        learner.budget = Budget.from_saved(meta["budget"])
        check.restore_state(learner.rng, meta["rng"])
        return learner
