"""How a tabular learner lays out its tables over the agents of a PettingZoo env.

A table is indexed by an agent's flat observation index and flat action index. Agents may share one
table (``share``): the paper shares one table per leg role (``Q_f``, ``Q_c``, ``Q_r``), so that the
mirrored legs ``L1`` and ``R1`` learn one controller together.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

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
        """The space element of a flat index (an int for Discrete, an array for MultiDiscrete)."""
        if self.discrete:
            return int(index + self.start[0])
        return (int(index) // self.radix) % self.nvec + self.start


@dataclass(frozen=True)
class TableLayout:
    """Which table each agent uses, and the flat observation / action spaces of each table."""

    agents: tuple[str, ...]
    groups: dict[str, str]  # agent -> table key
    observations: dict[str, FlatSpace]  # agent -> its flat observation space
    actions: dict[str, FlatSpace]  # agent -> its flat action space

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
        return cls(agents, groups, observations, actions)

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
        agent = next(a for a in self.agents if self.groups[a] == table)
        return self.observations[agent].size, self.actions[agent].size
