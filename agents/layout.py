"""How a tabular learner lays out its tables over the agents of a PettingZoo env.

A table is indexed by an agent's flat observation index and flat action index. Agents may share one
table (``share``): the paper shares one table per leg role (``Q_f``, ``Q_c``, ``Q_r``), so that the
mirrored legs ``L1`` and ``R1`` learn one controller together.

The tables of a layout are stacked into one array per learned quantity (``TableLayout.n_rows`` x
``TableLayout.n_columns``): table ``key`` owns the rows ``table_start[key]`` to
``table_start[key] + n_observations - 1``, and every row is padded to the widest action space.
So agent ``i`` observing flat index ``o`` reads stacked row ``agent_start[i] + o``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np
from gymnasium import spaces


@dataclass(frozen=True)
class FlatSpace:
    """A ``Discrete`` or 1-D ``MultiDiscrete`` space as the integers ``0 .. size - 1``.

    ``MultiDiscrete`` values are read in mixed radix with the first component most significant.
    """

    nvec: np.ndarray
    start: np.ndarray
    discrete: bool

    @classmethod
    def of(cls, space: spaces.Space, what: str) -> FlatSpace:
        if isinstance(space, spaces.Discrete):
            return cls(np.array([space.n]), np.array([space.start]), True)
        if isinstance(space, spaces.MultiDiscrete) and space.nvec.ndim == 1:
            return cls(space.nvec.astype(np.int64), space.start.astype(np.int64), False)
        raise ValueError(
            f"{what}: tabular learners need Discrete or 1-D MultiDiscrete spaces, got {space}"
        )

    @property
    def size(self) -> int:
        return int(np.prod(self.nvec))

    @property
    def radix(self) -> np.ndarray:
        return np.cumprod(np.concatenate([self.nvec[1:], [1]])[::-1])[::-1]

    def index(self, value) -> np.ndarray:
        """Flat index of a value (or of a batch ``[..., len(nvec)]`` of MultiDiscrete values)."""
        value = np.asarray(value, dtype=np.int64)
        if self.discrete:
            return value - self.start[0]
        return (value - self.start) @ self.radix

    def value(self, index):
        """Return the space element of a flat index (an int for Discrete, an array for
        MultiDiscrete)."""
        if self.discrete:
            return int(index + self.start[0])
        return (int(index) // self.radix) % self.nvec + self.start


@dataclass(frozen=True)
class TableLayout:
    """Which table each agent uses, the flat observation / action spaces of each agent, and where
    each table lies in the stacked arrays (see the module docstring).

    Attributes:
        agents: every agent, in the env's ``possible_agents`` order (the agent order of the
            arrays below).
        groups: agent -> the key of the table it reads and writes.
        observations, actions: agent -> its flat observation / action space.
        variant: what the observations and actions mean, as the env describes itself (its
            ``variant`` mapping: the hexapod envs give their legs, zones, basis, coupling and
            obs_type), or None for an env that does not. Tables transfer only between envs of
            equal variants.
    """

    agents: tuple[str, ...]
    groups: dict[str, str]
    observations: dict[str, FlatSpace]
    actions: dict[str, FlatSpace]
    variant: dict | None = None

    @classmethod
    def from_env(cls, env, share: str | Mapping[str, str] | None = None) -> TableLayout:
        """Lay out tables for ``env`` (a PettingZoo ParallelEnv).

        ``share``: None (a table per agent), ``"roles"`` (the env's ``roles`` mapping, as the
        hexapod envs expose), or a mapping agent -> group name covering every agent.
        """
        agents = tuple(env.possible_agents)
        groups = cls._resolve_share(env, agents, share)
        observations = {
            a: FlatSpace.of(env.observation_space(a), f"observation space of {a}") for a in agents
        }
        actions = {a: FlatSpace.of(env.action_space(a), f"action space of {a}") for a in agents}
        for group in set(groups.values()):
            members = [a for a in agents if groups[a] == group]
            shapes = {(observations[a].size, actions[a].size) for a in members}
            if len(shapes) > 1:
                raise ValueError(
                    f"share: agents {members} share table {group!r} but their (observations, "
                    f"actions) sizes differ: {sorted(shapes)}"
                )
        variant = getattr(env, "variant", None)
        return cls(
            agents, groups, observations, actions, None if variant is None else dict(variant)
        )

    @staticmethod
    def _resolve_share(env, agents: Sequence[str], share) -> dict[str, str]:
        if share is None:
            return {a: a for a in agents}
        if share == "roles":
            roles = getattr(env, "roles", None)
            if roles is None:
                raise ValueError(
                    "share: 'roles' needs an env with a `roles` mapping (the hexapod envs)"
                )
            return {a: roles[a] for a in agents}
        if isinstance(share, Mapping):
            missing = [a for a in agents if a not in share]
            extra = [a for a in share if a not in agents]
            if missing or extra:
                raise ValueError(
                    f"share: the mapping must name every agent exactly; missing {missing}, "
                    f"unknown {extra}"
                )
            return {a: str(share[a]) for a in agents}
        raise ValueError(
            f"share: expected None, 'roles' or a mapping agent -> group, got {share!r}"
        )

    @property
    def tables(self) -> tuple[str, ...]:
        """Table keys, in order of first use by the agents."""
        return tuple(dict.fromkeys(self.groups[a] for a in self.agents))

    def table_shape(self, table: str) -> tuple[int, int]:
        """Return ``(n_observations, n_actions)`` of a table."""
        agent = next(a for a in self.agents if self.groups[a] == table)
        return self.observations[agent].size, self.actions[agent].size

    # -- the stacked arrays --------------------------------------------------------------------
    @cached_property
    def table_start(self) -> dict[str, int]:
        """Table key -> its first row in the stacked arrays."""
        sizes = [self.table_shape(key)[0] for key in self.tables]
        starts = np.concatenate([[0], np.cumsum(sizes)[:-1]]).tolist()
        return dict(zip(self.tables, starts, strict=True))

    @cached_property
    def n_rows(self) -> int:
        """Rows of the stacked arrays: the observations of every table."""
        return sum(self.table_shape(key)[0] for key in self.tables)

    @cached_property
    def n_columns(self) -> int:
        """Columns of the stacked arrays: the widest action space."""
        return max(self.table_shape(key)[1] for key in self.tables)

    @cached_property
    def agent_start(self) -> np.ndarray:
        """``[n_agents]`` int64: the first stacked row of each agent's table."""
        return np.array([self.table_start[self.groups[a]] for a in self.agents], dtype=np.int64)

    @cached_property
    def agent_n_actions(self) -> np.ndarray:
        """``[n_agents]`` int64: each agent's number of actions."""
        return np.array([self.actions[a].size for a in self.agents], dtype=np.int64)

    @cached_property
    def valid(self) -> np.ndarray:
        """``[n_rows, n_columns]`` bool: the cell is a real action of its row's table (not
        padding)."""
        widths = [self.table_shape(key) for key in self.tables]
        row_width = np.repeat([w for _, w in widths], [n for n, _ in widths])
        return np.arange(self.n_columns)[None, :] < row_width[:, None]

    @cached_property
    def rounds(self) -> tuple[np.ndarray, ...]:
        """The agents (indices) that update together, round after round: round ``k`` holds the
        ``k``-th agent of every table, so the agents of one round lie in distinct tables and
        the rounds in order update every shared table in agent order."""
        groups = [self.groups[a] for a in self.agents]
        rank = np.array([groups[:i].count(g) for i, g in enumerate(groups)], dtype=np.int64)
        return tuple(np.flatnonzero(rank == r) for r in range(int(rank.max()) + 1))

    @cached_property
    def round_slices(self) -> tuple[slice | np.ndarray, ...]:
        """:attr:`rounds`, each as a slice where its agents are consecutive (a view rather than a
        gather when indexing ``[n_agents, ...]`` arrays)."""
        return tuple(
            slice(int(at[0]), int(at[0]) + at.size)
            if np.array_equal(at, np.arange(at[0], at[0] + at.size))
            else at
            for at in self.rounds
        )

    # -- values to flat indices ----------------------------------------------------------------
    def agents_in(self, values: Mapping, what: str) -> tuple[list[str], np.ndarray]:
        """Return the agents keyed in ``values``, in agent order, and their indices; ValueError
        naming ``what`` for an unknown agent."""
        agents = [agent for agent in self.agents if agent in values]
        if len(agents) != len(values):
            unknown = [agent for agent in values if agent not in self._agent_index]
            raise ValueError(f"{what}: unknown agents {unknown}; agents are {self.agents}")
        return agents, np.array([self._agent_index[a] for a in agents], dtype=np.int64)

    def flat(self, agents: list[str], values: Mapping, what: str, space: str) -> np.ndarray:
        """Return ``[len(agents)]`` int64: the flat index of ``values[agent]`` in each agent's
        ``space`` (``"observations"`` or ``"actions"``).

        Every value is checked (integers, the right shape, each component inside its space); a bad
        one is a ValueError naming ``what`` and the values.
        """
        flat = np.empty(len(agents), dtype=np.int64)
        everyone = len(agents) == len(self.agents)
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

    @cached_property
    def _agent_index(self) -> dict[str, int]:
        return {agent: i for i, agent in enumerate(self.agents)}

    @cached_property
    def _space_groups(self) -> dict[str, list[tuple]]:
        """Per space, the agents with equal spaces: ``(names, indices, start, nvec, radix,
        discrete)``, so that :meth:`flat` converts each group in one operation."""
        result = {}
        for kind in ("observations", "actions"):
            spaces_of = getattr(self, kind)
            groups: dict[tuple, list[str]] = {}
            for agent in self.agents:
                space = spaces_of[agent]
                key = (tuple(space.nvec.tolist()), tuple(space.start.tolist()), space.discrete)
                groups.setdefault(key, []).append(agent)
            result[kind] = [
                (
                    agents,
                    np.array([self._agent_index[a] for a in agents], dtype=np.int64),
                    spaces_of[agents[0]].start,
                    spaces_of[agents[0]].nvec,
                    spaces_of[agents[0]].radix,
                    spaces_of[agents[0]].discrete,
                )
                for agents in groups.values()
            ]
        return result


def check_env_matches(layout: TableLayout, env: Any) -> None:
    """Check that ``env`` has the agents and spaces ``layout`` was laid out for.

    Every learner that keeps tables or networks per agent runs this before it learns on an env
    (the tabular learners and every deep learner, :class:`agents.deep.DeepLearner`).

    Args:
        layout: the learner's layout (its agents, table groups and table shapes).
        env: a PettingZoo ``ParallelEnv``.

    Raises:
        ValueError: its ``possible_agents`` or a table's shape under ``layout``'s groups differ.
    """
    same_agents = tuple(env.possible_agents) == layout.agents
    other = TableLayout.from_env(env, layout.groups) if same_agents else None
    if other is None or any(
        other.table_shape(key) != layout.table_shape(key) for key in other.tables
    ):
        raise ValueError(
            "env: its agents or spaces differ from those the learner was made for "
            f"(agents {list(env.possible_agents)} vs {list(layout.agents)})"
        )
