"""Two-agent matrix games as PettingZoo ParallelEnvs: test helpers (not collected by pytest).

The cooperative games of the literature on independent learners (Claus & Boutilier 1998;
Kapetanakis & Kudenko 2002): both agents get the payoff of the joint action, rows = ``agent_0``'s
action.

- Climbing game (Claus & Boutilier 1998): optimum ``(a, a) = 11``, surrounded by penalties.
- Partially stochastic climbing game (Kapetanakis & Kudenko 2002): ``(b, b)`` pays 14 or 0 with
  probability 1/2 (mean 7, as in the deterministic game): an optimistic learner that keeps the
  best reward it has seen is fooled into ``(b, b)``.
- Penalty game: two optima ``(a, a)`` and ``(c, c)`` worth 10, miscoordination costs ``k``, and a
  safe ``(b, b) = 2``.

By default a game is one step (then both agents' episodes terminate) and the observation is the
constant ``Discrete(1)``. ``rounds > 1`` repeats it (the last round truncates), and
``observation="last"`` lets each agent observe the previous joint action (``MultiDiscrete``, with
``n`` meaning "none yet"); ``observation="box"`` gives a ``Box`` space (tabular learners refuse it).
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv

CLIMBING = np.array([[11, -30, 0], [-30, 7, 6], [0, 0, 5]], dtype=np.float64)
AGENTS = ("agent_0", "agent_1")


def penalty(k: float = -100.0) -> np.ndarray:
    return np.array([[10, 0, k], [0, 2, 0], [k, 0, 10]], dtype=np.float64)


class MatrixGameEnv(ParallelEnv):
    """A repeated two-agent cooperative matrix game.

    Args:
        payoff: ``[n0, n1]`` shared rewards.
        stochastic: ``{(i, j): (low, high)}``: the joint action ``(i, j)`` pays ``low`` or ``high``
            with probability 1/2 each (instead of ``payoff[i, j]``).
        rounds: steps per episode; the last one truncates (a single round terminates).
        observation: ``"none"``, ``"last"`` or ``"box"`` (see the module docstring).
    """

    metadata: ClassVar[dict[str, Any]] = {"name": "matrix_game_v0", "render_modes": []}

    def __init__(
        self,
        payoff: np.ndarray,
        stochastic: dict[tuple[int, int], tuple[float, float]] | None = None,
        rounds: int = 1,
        observation: str = "none",
    ) -> None:
        self.payoff = np.asarray(payoff, dtype=np.float64)
        self.stochastic = dict(stochastic or {})
        self.rounds = rounds
        self.observation = observation
        self.possible_agents = list(AGENTS)
        self.agents: list[str] = []
        n = self.payoff.shape
        self._actions = {a: spaces.Discrete(int(n[i])) for i, a in enumerate(AGENTS)}
        if observation == "none":
            obs_space = spaces.Discrete(1)
        elif observation == "last":
            obs_space = spaces.MultiDiscrete([n[0] + 1, n[1] + 1])
        else:
            obs_space = spaces.Box(0.0, 1.0, shape=(2,), dtype=np.float32)
        self._observations = dict.fromkeys(AGENTS, obs_space)
        self.np_random = np.random.default_rng()

    def observation_space(self, agent: str) -> spaces.Space:
        return self._observations[agent]

    def action_space(self, agent: str) -> spaces.Space:
        return self._actions[agent]

    def reset(self, seed: int | None = None, options: dict | None = None):
        if seed is not None:
            self.np_random = np.random.default_rng(seed)
        self.agents = self.possible_agents[:]
        self._round = 0
        self._last = np.array(self.payoff.shape, dtype=np.int64)  # "none yet"
        return self._observe(), {a: {} for a in self.agents}

    def step(self, actions: dict[str, int]):
        joint = (int(actions["agent_0"]), int(actions["agent_1"]))
        reward = self.payoff[joint]
        if joint in self.stochastic:
            reward = self.stochastic[joint][int(self.np_random.integers(2))]
        self._round += 1
        self._last = np.array(joint, dtype=np.int64)
        done = self._round >= self.rounds
        observations = self._observe()
        rewards = dict.fromkeys(self.agents, float(reward))
        terminations = dict.fromkeys(self.agents, done and self.rounds == 1)
        truncations = dict.fromkeys(self.agents, done and self.rounds > 1)
        infos = {a: {} for a in self.agents}
        if done:
            self.agents = []
        return observations, rewards, terminations, truncations, infos

    def _observe(self) -> dict[str, Any]:
        if self.observation == "none":
            return dict.fromkeys(self.possible_agents, 0)
        if self.observation == "last":
            return {a: self._last.copy() for a in self.possible_agents}
        return {a: np.zeros(2, dtype=np.float32) for a in self.possible_agents}


def climbing_game(**kwargs: Any) -> MatrixGameEnv:
    return MatrixGameEnv(CLIMBING, **kwargs)


def stochastic_climbing_game(**kwargs: Any) -> MatrixGameEnv:
    return MatrixGameEnv(CLIMBING, stochastic={(1, 1): (14.0, 0.0)}, **kwargs)


def penalty_game(k: float = -100.0, **kwargs: Any) -> MatrixGameEnv:
    return MatrixGameEnv(penalty(k), **kwargs)
