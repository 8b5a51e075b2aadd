"""Episodes as the learning loop sees them: flat observation indices in, actions out.

The loop of :mod:`agents.training` runs ``n_runs`` episodes in lockstep through an *episode
source*: :class:`EnvEpisodes` adapts any PettingZoo ``ParallelEnv`` (one run, the dicts of its
API), :class:`RobotRuns` steps the robots of ``n_runs`` separate hexapod envs (whatever their
backend) as one batch (:func:`agents.batched.learn_seeds`). Both give, at every step, each
live agent's flat observation index per run (``[n_live, n_runs]``, agent-major) and take the
actions in the same layout.

:func:`run_episode` runs one episode of a ParallelEnv with any policy (evaluation, tests).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np

from agents.layout import TableLayout
from hexapod_envs.backend import Robots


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
    """What :func:`run_episode` returns, and what ``on_episode_end`` callbacks receive."""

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
        """The mean return over the agents (with a shared reward, the return itself)."""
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
    """``[len(agents)]`` arrays of the acting ``agents`` in ``transition``: their flat next
    observations (int64), rewards (float64) and terminations (bool). A field that lacks one of
    them, a bad next observation or a reward that is not finite is a ValueError naming it."""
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


@dataclass(frozen=True)
class Step:
    """What an episode source returns for one step of every run.

    ``[n_acting, n_runs]`` arrays are over the agents that acted (``live`` before the step).
    """

    rewards: np.ndarray
    """``[n_acting, n_runs]`` float64 (a view may broadcast one reward per run)."""
    next_observations: np.ndarray
    """``[n_acting, n_runs]`` flat observation indices after the step."""
    terminal: np.ndarray
    """``[n_acting, n_runs]`` bool: the agent's episode terminated (no bootstrap)."""
    finished: bool
    """Every run's episode has ended."""
    transition: Transition | None = None
    """The step in the env's dicts, for callbacks (one run only)."""
    infos: dict | None = None
    """The env's infos of the step (one run only)."""
    episode: Episode | None = None
    """The episode just finished (one run only)."""


class EnvEpisodes:
    """Episodes of one PettingZoo ``ParallelEnv`` with discrete spaces, for one run.

    Every observation the env gives and every reward is checked (a ValueError names what is
    wrong); agents that leave the episode early stop acting, as ``env.agents`` says.
    """

    episode_length = None  # the env decides when an episode ends

    def __init__(self, env, layout: TableLayout, reset_options: Mapping | None) -> None:
        self.env, self.layout, self.reset_options = env, layout, reset_options

    def reset(self, seeds: list[int]) -> None:
        """Reset the env with ``seeds[0]``."""
        observations, self._infos = self.env.reset(seed=seeds[0], options=self.reset_options)
        self._returns = dict.fromkeys(self.env.agents, 0.0)
        self._length = 0
        if not self.env.agents:
            raise ValueError("env: reset() left no live agents, so there is nothing to learn")
        self._observe(observations)

    @property
    def live(self) -> np.ndarray:
        """Indices (in the layout's agent order) of the agents acting at the next step."""
        return self._live

    def step(self, actions: np.ndarray) -> Step:
        """Step the env with ``actions [n_live, 1]`` (flat action indices of the live agents)."""
        spaces = self.layout.actions
        agents, observations = self._agents, self._observed
        action_dict = {
            a: spaces[a].value(x) for a, x in zip(agents, actions[:, 0].tolist(), strict=True)
        }
        next_observations, rewards, terminations, truncations, infos = self.env.step(action_dict)
        transition = Transition(
            observations, action_dict, rewards, next_observations, terminations, truncations
        )
        next_flat, reward, terminal = transition_arrays(self.layout, agents, transition)
        for agent, value in rewards.items():
            self._returns[agent] = self._returns.get(agent, 0.0) + float(value)
        self._length += 1
        finished = not self.env.agents
        if not finished:
            self._observe(next_observations)
        episode = Episode(self._returns, self._length, infos, True) if finished else None
        return Step(
            reward[:, None], next_flat[:, None], terminal[:, None], finished, transition, infos,
            episode,
        )  # fmt: skip

    def _observe(self, observations: Mapping) -> None:
        """Take the live agents' observations for the next step."""
        live = {agent: observations[agent] for agent in self.env.agents}
        self._agents, self._live = self.layout.agents_in(live, "observations")
        self._observed = {agent: live[agent] for agent in self._agents}
        self._flat = self.layout.flat(self._agents, self._observed, "observations", "observations")

    @property
    def observations(self) -> np.ndarray:
        """The live agents' flat observations for the next step, ``[n_live, 1]``."""
        return self._flat[:, None]


class RobotRuns:
    """The episodes of ``n_runs`` separate hexapod envs, their robots stepped as one batch.

    Run ``i`` is what the env gives when it is reset with run ``i``'s episode seeds: every
    episode starts the robots with ``init`` (what the env's reset passes its robots: None for the
    configured start) and lasts ``max_cycles`` steps; every agent gets its robot's reward. Each
    robot draws its random numbers (a random start, action failures, slip, physical noise) from
    a generator seeded with its episode seed, as its env would from its own.

    ``returns`` collects every finished episode's return per run.
    """

    def __init__(self, robots: Robots, max_cycles: int, init: Any) -> None:
        self.robots, self.init, self.n_runs = robots, init, robots.n
        self.model = robots.model
        self.episode_length = max_cycles
        self.live = np.arange(self.model.n_legs)
        self._draws = robots.draws_random(init)
        self._idle = np.random.default_rng(0)  # for robots that draw nothing: never drawn from
        self._idle_state = self._idle.bit_generator.state
        self._terminal = np.zeros((self.model.n_legs, self.n_runs), dtype=bool)
        self._return = np.zeros(self.n_runs)
        self.returns: list[np.ndarray] = []

    def reset(self, seeds: list[int]) -> None:
        """Start every run's next episode, with the episode seeds ``seeds``."""
        if not self._draws:
            generators = self._idle
        elif self.n_runs == 1:
            generators = np.random.default_rng(seeds[0])
        else:
            generators = [np.random.default_rng(seed) for seed in seeds]
        self._generators = generators
        self.robots.reset(generators, self.init)
        self._return[:] = 0.0
        self._steps = 0
        self._observe()

    def step(self, actions: np.ndarray) -> Step:
        """Step every robot with its legs' ``actions [n_legs, n_runs]``."""
        if self.n_runs == 1:  # one robot: the scalar step, without array overhead
            joint = int(self.model.encode_action(actions[:, 0]))
            reward = np.array([self.robots.step_one(joint, self._generators)[0]])
        else:
            reward = self.robots.step(actions.T, self._generators).reward
        self._return += reward
        self._steps += 1
        finished = self._steps == self.episode_length
        if finished:
            self.returns.append(self._return.copy())
        observations = self._observe()
        rewards = np.broadcast_to(reward, observations.shape)
        return Step(rewards, observations, self._terminal, finished)

    def _observe(self) -> np.ndarray:
        """``[n_legs, n_runs]``: every leg's observation index (agent-major, C order)."""
        self.observations = self.robots.observe_index().T.copy()
        return self.observations

    def check_idle(self) -> None:
        """Raise if the robots drew random numbers though they said they would not (batched
        runs would then differ from separate ones)."""
        if self._idle.bit_generator.state != self._idle_state:
            raise RuntimeError("the robots drew random numbers: batched runs would differ")

    def team_returns(self, n_agents: int) -> np.ndarray:
        """``[n_runs, finished episodes]``: each run's ``Episode.team_return`` of every finished
        episode, rounded as a separate run's (numpy's mean of the list of the ``n_agents`` equal
        returns, whose rounding a mean over an array axis need not share)."""
        returns = np.stack(self.returns, 1) if self.returns else np.empty((self.n_runs, 0))
        values, inverse = np.unique(returns, return_inverse=True)
        means = np.array([np.mean([value] * n_agents) for value in values.tolist()])
        return means[inverse].reshape(returns.shape)
