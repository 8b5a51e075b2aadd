"""The tabular learner base class: seeding, tables, acting, the learning loop, save / load.

A learner works on any PettingZoo ``ParallelEnv`` whose spaces are ``Discrete`` or 1-D
``MultiDiscrete`` (:class:`~agents.layout.TableLayout` flattens them). A subclass writes only its
update rule (:meth:`TabularLearner._update_rows`), its tables (:meth:`_initial_arrays`) and its
validated hyperparameters; everything else is here.

Storage. Every learned array (``q``, ``r_max``, a policy, ...) is *one* numpy array over all tables:
the tables are stacked along the rows (table ``k`` owns rows ``offset[k] .. offset[k] + n_obs[k]``)
and padded to the widest action space (padding columns hold ``-inf`` in value arrays, so that
``max`` / ``argmax`` over a row only see real actions). So the update of several agents is one
vectorised operation, and learners batched over seeds stack the rows once more. Every array is
C-contiguous (made so, loaded as copies), because updates write through its flat view
(:func:`cells`).
:meth:`TabularLearner.tables` gives the per-table views ``[n_obs, n_actions]``.

Semantics fixed here, for every learner:

- Greedy actions break ties by the lowest action index (``np.argmax``), so ``act(obs,
  explore=False)`` and ``greedy_controller()`` are deterministic and agree.
- Exploration is epsilon-greedy per agent: each agent independently takes a uniformly random action
  with probability ``p_explore = exploration(progress)``, ``progress`` being the elapsed fraction of
  the current ``learn()`` budget.
- An update never bootstraps through a real termination and always bootstraps through a
  truncation (a time limit is not the end of the task).
- Agents that share a table are updated one after the other, in agent order (``possible_agents``):
  each update reads the table as the previous agent left it. Agents in different tables are
  independent, so the update runs in "rounds" (the first member of every table, then the second,
  ...), each round vectorised.
- ``learn()`` resets the env with a seed drawn from the learner's generator for every episode, so a
  run is determined by the learner's seed, and a saved learner continues exactly as the original.
"""

from __future__ import annotations

import copy
import io
import json
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar, NamedTuple

import numpy as np

from agents.callbacks import Callback, CallbackList, ProgressBarCallback
from agents.controller import LookupTableController
from agents.layout import FlatSpace, TableLayout
from agents.schedules import LinearSchedule, Schedule, schedule_from_dict
from hexapod_envs import validation as check
from hexapod_envs.files import write_atomically

FORMAT = "hexapod-gaits/tabular-learner"
FORMAT_VERSION = 1


EPISODE_SEEDS = 2**31 - 1
"""Episode seeds are drawn from ``[0, EPISODE_SEEDS)``."""


def episode_seed(uniform: float) -> int:
    """The episode seed drawn as the double ``uniform`` in ``[0, 1)``."""
    return int(uniform * EPISODE_SEEDS)


def _two_columns(values: np.ndarray, rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``values[rows, 0]`` and ``values[rows, 1]`` of float64 ``values [n, 2]``, gathered as one
    16-byte item per row (seen as a complex number, whose bytes a gather copies as they are)."""
    pairs = np.ascontiguousarray(values).view(np.complex128)[:, 0][rows]
    return pairs.real, pairs.imag


def row_max(values: np.ndarray, rows: np.ndarray) -> np.ndarray:
    """``values[rows].max(axis=-1)``, bit for bit, but fast for rows of two values (the cyclic
    basis).

    numpy reduces a short last axis row by row (a loop call per row: slow for thousands of rows,
    as when learners are batched over seeds). For two columns that reduction is one call of
    ``np.maximum``, made here on the two gathered columns at once: the same element, signed zeros
    and NaN included (``tests/test_batched.py`` checks the bits).
    """
    if values.shape[-1] != 2 or values.dtype != np.float64:
        return values.take(rows, axis=0).max(axis=-1)
    return np.maximum(*_two_columns(values, rows))  # np.max is np.maximum.reduce


def row_argmax(values: np.ndarray, rows: np.ndarray) -> np.ndarray:
    """``np.argmax(values[rows], axis=-1)`` (the first maximum; a NaN counts as the maximum), fast
    for rows of two values as :func:`row_max`."""
    if values.shape[-1] != 2 or values.dtype != np.float64:
        return np.argmax(values.take(rows, axis=0), axis=-1)
    a, b = _two_columns(values, rows)
    return (~np.isnan(a) & ((b > a) | np.isnan(b))).astype(np.int64)


def cells(values: np.ndarray, rows: np.ndarray, actions: np.ndarray) -> np.ndarray:
    """The indices of ``values[rows, actions]`` in ``values.ravel()``: one gather from the flat
    view is several times faster than numpy's two-dimensional fancy indexing."""
    return rows * values.shape[1] + actions


class Transition(NamedTuple):
    """One joint step, as PettingZoo's ``ParallelEnv.step`` gives it (dicts keyed by agent)."""

    observations: dict
    actions: dict
    rewards: dict
    next_observations: dict
    terminations: dict
    truncations: dict


@dataclass(frozen=True)
class Episode:
    """What :func:`run_episode` returns."""

    returns: dict[str, float]  # agent -> undiscounted return
    length: int  # steps taken
    infos: dict  # the last step's infos
    finished: bool  # the episode ended (all agents done), rather than being stopped

    @property
    def team_return(self) -> float:
        """The mean return over the agents (with a shared reward, the return itself)."""
        return float(np.mean(list(self.returns.values())))


@dataclass(frozen=True)
class Budget:
    """The budget of a ``learn()`` run: ``total`` steps or episodes, ``elapsed`` so far."""

    unit: str  # "steps" or "episodes"
    total: int
    elapsed: int = 0

    @property
    def progress(self) -> float:
        return self.elapsed / self.total

    @classmethod
    def of(cls, episodes: int | None, steps: int | None, caller: str = "learn") -> Budget:
        """The budget of ``episodes`` episodes or ``steps`` steps (exactly one), validated."""
        if (episodes is None) == (steps is None):
            raise ValueError(
                f"{caller}: give exactly one of episodes or steps, got episodes={episodes!r}, "
                f"steps={steps!r}"
            )
        unit, total = ("episodes", episodes) if steps is None else ("steps", steps)
        return cls(unit, check.integer(unit, total, 1))


def run_episode(
    env,
    policy: Callable[[dict], dict],
    *,
    seed: int | None = None,
    options: dict | None = None,
    on_step: Callable[[Transition, dict], bool] | None = None,
) -> Episode:
    """Run one episode of a ParallelEnv with ``policy(observations) -> actions``.

    ``on_step(transition, infos)`` is called after every step; returning False stops the episode
    after that step. Observations passed on are those of the live agents (``env.agents``).
    """
    observations, infos = env.reset(seed=seed, options=options)
    returns = dict.fromkeys(env.agents, 0.0)
    length = 0
    while env.agents:
        observations = {agent: observations[agent] for agent in env.agents}
        actions = policy(observations)
        next_observations, rewards, terminations, truncations, infos = env.step(actions)
        for agent, reward in rewards.items():
            returns[agent] = returns.get(agent, 0.0) + float(reward)
        length += 1
        transition = Transition(
            observations, actions, rewards, next_observations, terminations, truncations
        )
        if on_step is not None and not on_step(transition, infos):
            break
        observations = next_observations
    return Episode(returns, length, infos, finished=not env.agents)


class TabularLearner:
    """Base of the tabular learners (see the module docstring for the shared semantics).

    Args:
        env: a PettingZoo ParallelEnv with Discrete / MultiDiscrete spaces; only its spaces are used
            here (``learn`` takes the env to learn on).
        share: None (a table per agent), ``"roles"`` (the env's ``roles``: the paper's
            ``Q_f, Q_c, Q_r``) or a mapping agent -> table key.
        gamma: discount, in ``[0, 1)``.
        exploration: the ``p_explore`` schedule; default the paper's linear decay from 1 to 0.
        seed: seeds the learner's generator (exploration and the env seeds of ``learn``).
    """

    name: ClassVar[str] = "tabular"
    hyperparameter_names: ClassVar[tuple[str, ...]] = ("gamma",)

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
        self._build_rows()
        self._start_fresh(seed)

    def _start_fresh(self, seed: int | None) -> None:
        """Seed the generator, and set the tables and counters to their state before learning."""
        self.seed = seed
        self.rng = np.random.default_rng(seed)
        self.arrays: dict[str, np.ndarray] = self._initial_arrays()
        self.scalars: dict[str, float] = self._initial_scalars()
        self.num_timesteps = 0
        self.num_episodes = 0
        self.budget = Budget("steps", 1)

    def reseeded(self, seed: int | None) -> TabularLearner:
        """A new learner, as the constructor makes it with this one's env, ``share`` and
        hyperparameters, seeded ``seed`` (nothing learned), without laying out its tables again:
        learners batched over seeds make thousands. The two share their layout, which no learner
        changes after construction."""
        learner = copy.copy(self)
        learner._start_fresh(check.seed("seed", seed))
        return learner

    # -- layout ----------------------------------------------------------------------------------
    def _build_rows(self) -> None:
        """Row offsets of the stacked tables and, per agent, its table's offset and width."""
        layout = self.layout
        shapes = np.array([layout.table_shape(key) for key in layout.tables], dtype=np.int64)
        starts = np.concatenate([[0], np.cumsum(shapes[:, 0])[:-1]])
        self._table_start = dict(zip(layout.tables, starts.tolist(), strict=True))
        self._table_shape = dict(zip(layout.tables, map(tuple, shapes.tolist()), strict=True))
        self.n_rows, self.n_columns = int(shapes[:, 0].sum()), int(shapes[:, 1].max())
        self._agent_index = {agent: i for i, agent in enumerate(layout.agents)}
        groups = [layout.groups[agent] for agent in layout.agents]
        self._agent_start = np.array([self._table_start[g] for g in groups], dtype=np.int64)
        self._space_groups = {
            space: self._group_spaces(getattr(layout, space))
            for space in ("observations", "actions")
        }
        self._agent_n_actions = np.array([self._table_shape[g][1] for g in groups], dtype=np.int64)
        rank = np.array([groups[:i].count(g) for i, g in enumerate(groups)], dtype=np.int64)
        self._rounds = [np.flatnonzero(rank == r) for r in range(int(rank.max()) + 1)]
        columns = np.arange(self.n_columns)
        row_width = np.repeat(shapes[:, 1], shapes[:, 0])
        self._valid = columns[None, :] < row_width[:, None]  # [n_rows, n_columns]

    def _group_spaces(self, spaces: Mapping[str, FlatSpace]) -> list[tuple]:
        """Agents with equal spaces, as ``(names, indices, start, nvec, radix, discrete)``."""
        groups: dict[tuple, list[str]] = {}
        for agent in self.layout.agents:
            space = spaces[agent]
            key = (tuple(space.nvec.tolist()), tuple(space.start.tolist()), space.discrete)
            groups.setdefault(key, []).append(agent)
        result = []
        for agents in groups.values():
            space = spaces[agents[0]]
            index = np.array([self._agent_index[a] for a in agents], dtype=np.int64)
            result.append((agents, index, space.start, space.nvec, space.radix, space.discrete))
        return result

    def value_array(self, fill: float) -> np.ndarray:
        """A ``[n_rows, n_columns]`` value array: ``fill`` on real actions, ``-inf`` on padding."""
        return np.where(self._valid, float(fill), -np.inf)

    def tables(self, name: str = "q") -> dict[str, np.ndarray]:
        """Views of one learned table per table key: ``[n_obs, n_actions]`` (or ``[n_obs]``)."""
        if name not in self.arrays:
            raise ValueError(f"name: expected one of {sorted(self.arrays)}, got {name!r}")
        array = self.arrays[name]
        views = {}
        for key, start in self._table_start.items():
            n_obs, n_actions = self._table_shape[key]
            rows = array[start : start + n_obs]
            views[key] = rows[:, :n_actions] if array.ndim == 2 else rows
        return views

    @property
    def q(self) -> dict[str, np.ndarray]:
        """The Q tables, one ``[n_obs, n_actions]`` view per table key."""
        return self.tables("q")

    def _agents_in(self, values: Mapping, what: str) -> tuple[list[str], np.ndarray]:
        """The agents keyed in ``values``, in agent order, and their indices."""
        agents = [agent for agent in self.layout.agents if agent in values]
        if len(agents) != len(values):
            unknown = [agent for agent in values if agent not in self._agent_index]
            raise ValueError(f"{what}: unknown agents {unknown}; agents are {self.layout.agents}")
        return agents, np.array([self._agent_index[a] for a in agents], dtype=np.int64)

    def _flat(self, agents: list[str], values: Mapping, what: str, space: str) -> np.ndarray:
        """The flat indices of ``values[agent]`` in each agent's observation or action space.

        FlatSpace's mixed radix, batched over the agents with equal spaces; every value is checked
        (integers, right shape, each component inside its space).
        """
        flat = np.empty(len(agents), dtype=np.int64)
        everyone = len(agents) == len(self.layout.agents)
        position = None if everyone else {agent: i for i, agent in enumerate(agents)}
        for names, index, start, nvec, radix, discrete in self._space_groups[space]:
            if position is not None:
                names = [agent for agent in names if agent in position]
                index = [position[agent] for agent in names]
                if not names:
                    continue
            shape = (len(names),) if discrete else (len(names), nvec.size)
            try:
                value = np.array([values[agent] for agent in names])
            except ValueError:
                value = None
            if value is None or value.shape != shape or value.dtype.kind not in "iu":
                got = {agent: values[agent] for agent in names}
                raise ValueError(
                    f"{what}: expected integer elements of the {space} spaces, got {got}"
                )
            offset = value - (start[0] if discrete else start)
            above = offset.max() >= nvec[0] if discrete else (offset >= nvec).any()
            if above or offset.min() < 0:
                got = {agent: values[agent] for agent in names}
                raise ValueError(f"{what}: values outside the agents' {space} spaces: {got}")
            flat[index] = offset if discrete else offset @ radix
        return flat

    # -- acting ----------------------------------------------------------------------------------
    @property
    def p_explore(self) -> float:
        """The exploration probability now (at the current point of the current budget)."""
        return self.exploration(self.budget.progress)

    def act(self, observations: Mapping, explore: bool = True) -> dict:
        """Epsilon-greedy actions (``explore=True``) or greedy ones, for the agents observed."""
        return self._act_rows(*self._rows(observations, "observations"), explore)

    def _rows(self, observations: Mapping, what: str) -> tuple[list[str], np.ndarray, np.ndarray]:
        """The observed agents (in agent order), their indices and their stacked table rows."""
        agents, index = self._agents_in(observations, what)
        obs = self._flat(agents, observations, what, "observations")
        return agents, index, self._agent_start[index] + obs

    def _act_rows(
        self, agents: list[str], index: np.ndarray, rows: np.ndarray, explore: bool
    ) -> dict:
        actions = self._greedy_rows(rows)
        if explore:
            draw = self.rng.random((2, index.size))
            actions = self._explore(actions, draw[0], draw[1], self._agent_n_actions[index])
        spaces = self.layout.actions
        return {a: spaces[a].value(x) for a, x in zip(agents, actions.tolist(), strict=True)}

    def _explore(
        self,
        greedy: np.ndarray,
        explore_draw: np.ndarray,
        action_draw: np.ndarray,
        n_actions: np.ndarray | int,
    ) -> np.ndarray:
        """Epsilon-greedy: each ``greedy`` action is replaced by a random one where its uniform
        ``explore_draw < p_explore``; the random action is ``action_draw`` (uniform) scaled to
        its ``n_actions``. All four broadcast together."""
        explore = explore_draw < self.p_explore
        random = (action_draw * n_actions).astype(np.int64)
        # np.where(explore, random, greedy), as arithmetic: several times faster on many actions
        return greedy + explore * (random - greedy)

    def _greedy_rows(self, rows: np.ndarray) -> np.ndarray:
        """The greedy action index of each stacked row (ties: lowest index)."""
        return row_argmax(self.arrays["q"], rows)

    def greedy_controller(self) -> LookupTableController:
        """The greedy policy as a lookup-table (cellular automaton) controller."""
        return LookupTableController(
            self.layout,
            {
                key: self._greedy_rows(start + np.arange(self._table_shape[key][0]))
                for key, start in self._table_start.items()
            },
        )

    # -- learning --------------------------------------------------------------------------------
    def update(self, transition: Transition) -> None:
        """Learn from one joint transition (the agents that acted in it)."""
        self._update(transition)

    def _update(self, transition: Transition, observed: tuple | None = None) -> None:
        """:meth:`update`, reusing ``observed = _rows(transition.observations)`` if given."""
        agents, index = self._agents_in(transition.actions, "actions")
        for what, values in zip(Transition._fields, transition, strict=True):
            if not values.keys() >= set(agents):
                missing = [agent for agent in agents if agent not in values]
                raise ValueError(f"transition.{what}: missing agents {missing}")
        if observed is None or observed[0] != agents:
            observed = self._rows(
                {a: transition.observations[a] for a in agents}, "transition.observations"
            )
        rows = observed[2]
        action = self._flat(agents, transition.actions, "transition.actions", "actions")
        next_rows = self._agent_start[index] + self._flat(
            agents, transition.next_observations, "transition.next_observations", "observations"
        )
        reward = np.array([transition.rewards[a] for a in agents], dtype=np.float64)
        terminal = np.array([bool(transition.terminations[a]) for a in agents])
        if not np.isfinite(reward).all():
            raise ValueError(f"transition.rewards: expected finite rewards, got {reward}")
        for at in self._update_rounds(index, rows, next_rows):
            self._update_rows(rows[at], action[at], reward[at], next_rows[at], terminal[at])

    @staticmethod
    def _one_round_suffices(rows: np.ndarray, next_rows: np.ndarray) -> bool:
        """Whether no agent writes a row that another one writes or reads (stacked rows)."""
        written = rows.tolist()
        return len(set(written)) == len(written) and set(next_rows.tolist()).isdisjoint(written)

    def _update_rounds(
        self, index: np.ndarray, rows: np.ndarray, next_rows: np.ndarray
    ) -> list[np.ndarray | slice]:
        """Which agents (positions in ``index``) to update together, round after round.

        Agents in one round lie in distinct tables. When no agent reads a row that another one
        writes, all agents form one round: the result equals the agent-order sequence.
        """
        if len(self._rounds) == 1 or self._one_round_suffices(rows, next_rows):
            return [slice(None)]
        position = np.full(len(self.layout.agents), -1)
        position[index] = np.arange(index.size)
        rounds = [position[members] for members in self._rounds]
        return [at[at >= 0] for at in rounds if (at >= 0).any()]

    def _next_values(
        self,
        values: np.ndarray,
        next_rows: np.ndarray,
        terminal: np.ndarray,
        floor: float | np.ndarray = -np.inf,
    ) -> np.ndarray:
        """``gamma * max(max_a' values[s', a'], floor)``, and 0 where the transition terminated.

        ``floor``: a number, or one per row (learners batched over seeds keep one per seed).
        """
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
        """``gamma * max(max_a' values[rows, a'], floor)`` (a floor of ``-inf`` changes no bit, so
        it is not applied)."""
        best = row_max(values, rows)
        if isinstance(floor, np.ndarray) or floor > -np.inf:
            best = np.maximum(best, floor)
        return self.gamma * best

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
        self._check_env(env)
        budget = Budget.of(episodes, steps)
        unit = budget.unit
        callback = self._callback(callbacks, progress_bar)
        self.budget = budget
        callback.init_callback(self)
        callback.on_training_start()
        running = True

        observed: tuple | None = None

        def explore(observations: dict) -> dict:
            nonlocal observed
            observed = self._rows(observations, "observations")
            return self._act_rows(*observed, explore=True)

        def on_step(transition: Transition, infos: dict) -> bool:
            nonlocal running
            self._update(transition, observed)
            running = callback.on_step(transition, infos)
            self.num_timesteps += 1
            if unit == "steps":
                self._advance()
            return running and self.budget.elapsed < self.budget.total

        while running and self.budget.elapsed < self.budget.total:
            seed = self._episode_seed()
            episode = run_episode(env, explore, seed=seed, options=reset_options, on_step=on_step)
            if episode.length == 0:
                raise ValueError("env: reset() left no live agents, so there is nothing to learn")
            if episode.finished:
                running = callback.on_episode_end(episode) and running
                self.num_episodes += 1
                if unit == "episodes":
                    self._advance()
        callback.on_training_end()
        return self

    def _episode_seed(self) -> int:
        """The env's reset seed for the next episode, from one double of the learner's generator.

        A double rather than ``integers``: then everything a learner draws is doubles, one 64-bit
        word each, in order, which runs batched over seeds draw ahead in blocks
        (:mod:`agents.batched`)."""
        return episode_seed(self.rng.random())

    def _advance(self) -> None:
        self.budget = Budget(self.budget.unit, self.budget.total, self.budget.elapsed + 1)

    @staticmethod
    def _callback(callbacks, progress_bar: bool) -> Callback:
        if callbacks is None:
            callbacks = []
        elif isinstance(callbacks, Callback):
            callbacks = [callbacks]
        check.flag("progress_bar", progress_bar)
        return CallbackList([*callbacks, *([ProgressBarCallback()] if progress_bar else [])])

    def _check_env(self, env) -> None:
        layout = TableLayout.from_env(env, self.layout.groups)
        if layout.agents != self.layout.agents or any(
            layout.table_shape(key) != self._table_shape[key] for key in layout.tables
        ):
            raise ValueError(
                f"env: its agents or spaces differ from those the learner was made for "
                f"(agents {layout.agents} vs {self.layout.agents})"
            )

    # -- what a subclass writes ------------------------------------------------------------------
    def _initial_arrays(self) -> dict[str, np.ndarray]:
        """The learned tables before any update (``[n_rows, n_columns]`` or ``[n_rows]``)."""
        raise NotImplementedError

    def _initial_scalars(self) -> dict[str, float]:
        """Learned numbers that are not tables (saved with the metadata)."""
        return {}

    def _update_rows(
        self,
        rows: np.ndarray,
        actions: np.ndarray,
        rewards: np.ndarray,
        next_rows: np.ndarray,
        terminal: np.ndarray,
    ) -> None:
        """Apply the update rule to stacked rows that lie in distinct tables (one round)."""
        raise NotImplementedError

    def hyperparameters(self) -> dict[str, Any]:
        return {name: getattr(self, name) for name in self.hyperparameter_names}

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
            "tables": {key: list(shape) for key, shape in self._table_shape.items()},
            "num_timesteps": self.num_timesteps,
            "num_episodes": self.num_episodes,
            "budget": [self.budget.unit, self.budget.total, self.budget.elapsed],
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
        :data:`agents.registry.LEARNERS` by the saved name.
        """
        with np.load(path, allow_pickle=False) as data:
            if "metadata" not in data.files:
                raise ValueError(f"{path}: not a tabular learner file (no metadata)")
            meta = json.loads(data["metadata"].item())
            arrays = {key: data[key] for key in data.files if key != "metadata"}
        if meta.get("format") != FORMAT or meta.get("version") != FORMAT_VERSION:
            raise ValueError(
                f"{path}: not a tabular learner of format version {FORMAT_VERSION} "
                f"(format {meta.get('format')!r}, version {meta.get('version')!r})"
            )
        learner_cls = cls
        if cls is TabularLearner:
            from agents.registry import LEARNERS

            learner_cls = LEARNERS.get(meta["learner"])
        if learner_cls is None or learner_cls.name != meta["learner"]:
            raise ValueError(f"{path}: holds a {meta['learner']!r} learner, not a {cls.name!r}")
        learner = learner_cls(
            env,
            share=meta["groups"],
            exploration=schedule_from_dict(meta["exploration"]),
            seed=meta["seed"],
            **meta["hyperparameters"],
        )
        saved = {key: tuple(shape) for key, shape in meta["tables"].items()}
        if list(learner.layout.agents) != meta["agents"] or saved != learner._table_shape:
            raise ValueError(
                f"{path}: saved for agents {meta['agents']} with tables {saved}; the env gives "
                f"{list(learner.layout.agents)} with {learner._table_shape}"
            )
        for key, initial in learner.arrays.items():
            array = arrays.get(key)
            if array is None or array.shape != initial.shape or array.dtype != initial.dtype:
                raise ValueError(f"{path}: array {key!r} is missing or has the wrong shape / dtype")
        if set(meta["scalars"]) != set(learner.scalars):
            raise ValueError(f"{path}: scalars {sorted(meta['scalars'])} do not fit the learner")
        learner.arrays = {key: arrays[key].copy() for key in learner.arrays}
        learner.scalars = {key: float(value) for key, value in meta["scalars"].items()}
        learner.num_timesteps, learner.num_episodes = meta["num_timesteps"], meta["num_episodes"]
        learner.budget = Budget(*meta["budget"])
        if meta["rng"]["bit_generator"] != type(learner.rng.bit_generator).__name__:
            raise ValueError(f"{path}: generator {meta['rng']['bit_generator']} is not supported")
        learner.rng.bit_generator.state = meta["rng"]
        return learner
