"""Episodes of a PettingZoo ``ParallelEnv`` in its own dicts: one joint step
(:class:`Transition`), one episode's outcome (:class:`Episode`), and :func:`run_episode`, which
runs one episode with any policy (evaluation, tests). The learning loop
(:mod:`agents.training`) and the callbacks speak these types.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from agents.layout import TableLayout


class Transition(NamedTuple):
    """Hold one joint step, as PettingZoo's ``ParallelEnv.step`` gives it (dicts keyed by agent)."""

    observations: dict
    actions: dict
    rewards: dict
    next_observations: dict
    terminations: dict
    truncations: dict


@dataclass(frozen=True)
class Episode:
    """Hold what :func:`run_episode` returns, and what ``on_episode_end`` callbacks receive."""

    returns: dict[str, float]
    """Agent -> its undiscounted return."""
    length: int
    """Steps taken."""
    infos: dict
    """The last step's infos."""
    finished: bool
    """The episode ended (all agents done), rather than being stopped."""

    @property
    def team_return(self) -> float:
        """Return the mean return over the agents (with a shared reward, the return itself)."""
        return float(np.mean(list(self.returns.values())))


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


def transition_arrays(
    layout: TableLayout, agents: list[str], transition: Transition
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Return ``[len(agents)]`` arrays of the acting ``agents`` in ``transition``: their flat
    next observations (int64), rewards (float64) and terminations (bool).

    Raises:
        ValueError: a field that lacks one of them, a bad next observation or a reward that is
            not finite (named).
    """
    for what, values in zip(Transition._fields, transition, strict=True):
        if not values.keys() >= set(agents):
            missing = [agent for agent in agents if agent not in values]
            raise ValueError(f"transition.{what}: missing agents {missing}")
    next_flat = layout.flat(
        agents, transition.next_observations, "transition.next_observations", "observations"
    )
    reward = np.array([transition.rewards[a] for a in agents], dtype=np.float64)
    if not np.isfinite(reward).all():
        raise ValueError(f"transition.rewards: expected finite rewards, got {reward}")
    terminal = np.array([bool(transition.terminations[a]) for a in agents])
    return next_flat, reward, terminal
