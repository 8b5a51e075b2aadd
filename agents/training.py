"""The one learning loop of the tabular learners: ``n`` runs of one learner class, in lockstep.

Read top to bottom: :class:`Budget` (how long), :func:`learn_runs` (the loop), :func:`update_step`
(one step's update, in rounds of :class:`TransitionBatch`), :class:`Runs` (the runs' arrays
stacked), the draws (:class:`DirectDraws`, :class:`SeedStreams`) and the episode sources
(:class:`EnvEpisodes` over any PettingZoo ``ParallelEnv``, :class:`RobotRuns` over a batch of
hexapod robots of any backend).

:func:`learn_runs` is what ``TabularLearner.learn`` runs (one run, on the env it is given) and
what :func:`agents.batched.learn_seeds` runs (one run per seed, on robots stepped as one batch).
Each run is exactly what its learner's own ``learn()`` would be:

- every episode starts with one double drawn from the run's generator, the env's reset seed
  (:func:`episode_seed`); every step then draws ``random((2, n_live))`` from it (the
  epsilon-greedy numbers of the live agents); nothing else is drawn;
- the acting and update are the learner class's own (``greedy_actions``, ``update_batch``), on
  the runs' arrays stacked together (:class:`Runs`), exploring epsilon-greedily
  (:func:`epsilon_greedy`) with the learner's ``p_explore``;
- the budget (steps or episodes) and the exploration schedule span the whole call.

Callbacks see the env's own transitions; where runs are batched over seeds there are none, and
only the progress bar is offered.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from agents.callbacks import Callback, CallbackList, ProgressBarCallback
from agents.episodes import Episode, Transition, transition_arrays
from agents.layout import TableLayout
from hexapod_envs import validation as check
from hexapod_envs.backend import Robots

EPISODE_SEEDS = 2**31 - 1
"""Episode seeds are drawn from ``[0, EPISODE_SEEDS)``."""

BLOCK_DOUBLES = 1 << 20
"""At most this many exploration numbers are drawn ahead for a batch of runs (8 MiB)."""


# -- the budget and the callbacks --------------------------------------------------------------
@dataclass(frozen=True)
class Budget:
    """Count a ``learn()`` run's budget: ``total`` steps or episodes (``unit``), ``elapsed`` of
    them so far.

    A learner's ``budget`` is the one of its current (or last) ``learn()`` call; its exploration
    schedule reads ``progress``.
    """

    unit: str
    """``"steps"`` or ``"episodes"`` (``"generations"`` for the GA)."""
    total: int
    elapsed: int = 0

    @property
    def progress(self) -> float:
        """Return the elapsed fraction of the budget, in ``[0, 1]``."""
        return self.elapsed / self.total

    @property
    def spent(self) -> bool:
        """Return whether the whole budget has elapsed."""
        return self.elapsed >= self.total

    def advanced(self) -> Budget:
        """Return the budget one unit later."""
        return Budget(self.unit, self.total, self.elapsed + 1)

    @classmethod
    def of(cls, episodes: int | None, steps: int | None, caller: str = "learn") -> Budget:
        """Make the budget of ``episodes`` episodes or ``steps`` steps.

        Raises:
            ValueError: not exactly one of them given, or one that is not an integer >= 1
                (``caller`` names the call in the message).
        """
        if (episodes is None) == (steps is None):
            raise ValueError(
                f"{caller}: give exactly one of episodes or steps, got episodes={episodes!r}, "
                f"steps={steps!r}"
            )
        unit, total = ("episodes", episodes) if steps is None else ("steps", steps)
        return cls(unit, check.integer(unit, total, 1))

    def to_saved(self) -> list:
        """Return the budget as JSON: ``[unit, total, elapsed]``."""
        return [self.unit, self.total, self.elapsed]

    @classmethod
    def from_saved(cls, saved: Any) -> Budget:
        """Read the budget of :meth:`to_saved`'s list.

        Raises:
            ValueError: the list is not a budget (the message says what is wrong).
        """
        if not isinstance(saved, list) or len(saved) != 3:
            raise ValueError(f"budget: expected [unit, total, elapsed], got {saved!r:.80}")
        unit, total, elapsed = saved
        check.choice("budget unit", unit, ("steps", "episodes"))
        total = check.integer("budget total", total, 1)
        return cls(unit, total, check.integer("budget elapsed", elapsed, 0, total))

    def episode_lengths(self, length: int) -> list[int]:
        """Return the length of every episode this budget runs when every episode lasts
        ``length`` steps (the last may be cut short by a step budget)."""
        if self.unit == "episodes":
            return [length] * self.total
        full, rest = divmod(self.total, length)
        return [length] * full + ([rest] if rest else [])


def callback_of(
    callbacks: Callback | Sequence[Callback] | None,
    progress_bar: bool,
    bar: type[ProgressBarCallback] = ProgressBarCallback,
) -> CallbackList:
    """Combine ``callbacks`` (one, a list or None) and a progress bar (a ``bar``) if asked for.

    Raises:
        ValueError: an entry that is no :class:`~agents.callbacks.Callback`, or a
            ``progress_bar`` that is not a bool.
    """
    if callbacks is None:
        callbacks = []
    elif isinstance(callbacks, Callback):
        callbacks = [callbacks]
    check.flag("progress_bar", progress_bar)
    return CallbackList([*callbacks, *([bar()] if progress_bar else [])])


# -- the loop ---------------------------------------------------------------------------------
class Learner(Protocol):
    """Describe what the loop needs of a learner (``TabularLearner`` has it): its tables'
    layout, its generator and counters, its exploration probability now, and its rule's acting
    and update."""

    layout: TableLayout
    arrays: dict[str, np.ndarray]
    scalars: dict[str, float]
    rng: np.random.Generator
    budget: Budget
    num_timesteps: int
    num_episodes: int

    def greedy_actions(self, arrays: dict[str, np.ndarray], rows: np.ndarray) -> np.ndarray: ...

    @property
    def p_explore(self) -> float: ...

    def update_batch(self, arrays: dict[str, np.ndarray], batch: TransitionBatch) -> None: ...


def epsilon_greedy(
    greedy: np.ndarray,
    explore_draw: np.ndarray,
    action_draw: np.ndarray,
    n_actions: np.ndarray | int,
    p_explore: float,
) -> np.ndarray:
    """Return ``greedy`` with each action replaced by a random one where its uniform
    ``explore_draw < p_explore``; the random action is ``action_draw`` (uniform in ``[0, 1)``)
    scaled to its ``n_actions``. The four arrays broadcast together."""
    explore = explore_draw < p_explore
    random = (action_draw * n_actions).astype(np.int64)
    # np.where(explore, random, greedy), as arithmetic: several times faster on many actions
    return greedy + explore * (random - greedy)


def learn_runs(runs: Runs, source: EpisodeSource, budget: Budget, callback: Callback) -> None:
    """Learn every run of ``runs`` on ``source`` for ``budget`` (see the module docstring).

    Training stops early when a callback returns False. The first learner of ``runs`` acts and
    updates for all of them (they share one class and hyperparameters) and keeps the counters
    callbacks read; every learner ends with the same ``budget`` and its own arrays and counters.
    """
    learner = runs.learners[0]
    n_actions = learner.layout.agent_n_actions[:, None]
    learner.budget = budget
    callback.init_callback(learner)
    callback.on_training_start()
    draws = draws_for(runs, source, budget)
    sync, counts_steps = runs.n == 1 and bool(learner.scalars), budget.unit == "steps"
    running = True
    while running and not learner.budget.spent:
        seeds = [episode_seed(u) for u in draws.take(1)[0].tolist()]
        source.reset(seeds)
        while True:
            live = source.live
            rows = runs.rows(source.observations, live)
            draw = draws.take(2 * live.size).reshape(2, live.size, runs.n)
            greedy = learner.greedy_actions(runs.arrays, rows)
            actions = epsilon_greedy(greedy, draw[0], draw[1], n_actions[live], learner.p_explore)
            step = source.step(actions)
            next_rows = runs.rows(step.next_observations, live)
            update_step(
                learner, runs.arrays, live, rows, actions, step.rewards, next_rows, step.terminal
            )
            if sync:
                runs.sync_scalars()  # callbacks may read (or save) the learner
            running = callback.on_step(step.transition, step.infos)
            learner.num_timesteps += 1
            if counts_steps:
                learner.budget = learner.budget.advanced()
            if step.finished:
                if step.episode is not None:
                    running = callback.on_episode_end(step.episode) and running
                learner.num_episodes += 1
                if not counts_steps:
                    learner.budget = learner.budget.advanced()
                break
            if not running or learner.budget.spent:
                break
    runs.release()
    callback.on_training_end()


# -- one step's update -------------------------------------------------------------------------
def cells(values: np.ndarray, rows: np.ndarray, actions: np.ndarray) -> np.ndarray:
    """Return the indices of ``values[rows, actions]`` in ``values.ravel()`` (one gather from the
    flat view is several times faster than numpy's two-dimensional fancy indexing)."""
    return rows * values.shape[1] + actions


@dataclass(frozen=True)
class TransitionBatch:
    """Hold a batch of transitions for ``TabularLearner.update_batch``, each an array ``[B]``.

    Each transition is one agent's step in one run; the transitions of a batch lie in distinct
    tables or distinct runs, so no transition writes a row another one reads or writes: an
    update may treat them all at once, elementwise.
    """

    rows: np.ndarray
    """int64: the stacked row of the agent's observation (its table's start plus the
    observation's flat index; with ``n_runs`` runs, row ``r`` of run ``i`` is
    ``r * n_runs + i``)."""
    actions: np.ndarray
    """int64: the flat action taken."""
    rewards: np.ndarray
    """float64: the reward received (finite)."""
    next_rows: np.ndarray
    """int64: the stacked row of the agent's next observation."""
    terminal: np.ndarray
    """bool: the episode terminated there (do not bootstrap); a truncation is not terminal."""
    n_runs: int = 1
    """Runs whose arrays are stacked (``learn``: 1; ``learn_seeds``: one per seed)."""

    @property
    def runs(self) -> np.ndarray:
        """int64: the run of each transition (to index the ``[n_runs]`` scalar arrays)."""
        return self.rows % self.n_runs

    def cells(self, values: np.ndarray) -> np.ndarray:
        """Return the indices of the ``(row, action)`` cells in ``values.ravel()``, for a
        ``[rows, columns]`` array ``values``."""
        return cells(values, self.rows, self.actions)


def update_step(
    learner: Learner,
    arrays: dict[str, np.ndarray],
    agents: np.ndarray,
    rows: np.ndarray,
    actions: np.ndarray,
    rewards: np.ndarray,
    next_rows: np.ndarray,
    terminal: np.ndarray,
) -> None:
    """Learn from one step of every run: ``learner.update_batch`` round after round.

    ``agents`` are the indices of the agents that acted (in agent order); the other arguments
    are ``[len(agents), n_runs]``, as :class:`TransitionBatch` describes each entry. Agents in
    one round lie in distinct tables; when no agent of a single run reads or writes a row that
    another one writes, all agents form one round (the same result, in fewer operations).
    """
    n_runs = rows.shape[1]
    for at in rounds(learner.layout, agents, rows, next_rows):
        learner.update_batch(
            arrays,
            TransitionBatch(
                rows[at].ravel(),
                actions[at].ravel(),
                rewards[at].ravel(),
                next_rows[at].ravel(),
                terminal[at].ravel(),
                n_runs,
            ),
        )


def rounds(
    layout: TableLayout, agents: np.ndarray, rows: np.ndarray, next_rows: np.ndarray
) -> Sequence[np.ndarray | slice]:
    """Return which of ``agents`` (positions) update together, round after round."""
    rounds = layout.rounds
    if len(rounds) == 1:
        return [slice(None)]
    if rows.shape[1] == 1:
        written = rows.ravel().tolist()
        if len(set(written)) == len(written) and set(next_rows.ravel().tolist()).isdisjoint(
            written
        ):
            return [slice(None)]
    if agents.size == len(layout.agents):
        return layout.round_slices
    position = np.full(len(layout.agents), -1)
    position[agents] = np.arange(agents.size)
    located = [position[members] for members in rounds]
    return [at[at >= 0] for at in located if (at >= 0).any()]


# -- the runs' arrays --------------------------------------------------------------------------
class Runs:
    """Stack the learned arrays of ``n`` learners of one class, for one update per round.

    ``arrays`` holds every array of ``initial_arrays`` over the runs' rows interleaved (row ``r``
    of run ``i`` at ``r * n + i``, so that runs in the same state touch neighbouring memory) and
    every scalar of ``initial_scalars`` as an ``[n]`` array. One run's arrays are its learner's
    own (updated in place). :meth:`release` hands every learner its arrays back.
    """

    def __init__(self, learners: Sequence[Learner]) -> None:
        self.learners = list(learners)
        self.n = n = len(self.learners)
        first = self.learners[0]
        if n == 1:
            self.arrays = dict(first.arrays)
        else:
            self.arrays = {
                key: np.stack([each.arrays[key] for each in learners], 1).reshape(
                    -1, *array.shape[1:]
                )
                for key, array in first.arrays.items()
            }
        for key in first.scalars:
            self.arrays[key] = np.array([each.scalars[key] for each in learners], dtype=float)
        self.generators = [each.rng for each in learners]
        layout = first.layout
        self._agent_start = layout.agent_start[:, None]  # [n_agents, 1]
        self._run = np.arange(n)

    def rows(self, observations: np.ndarray, live: np.ndarray) -> np.ndarray:
        """Return ``[n_live, n]`` the stacked rows of the live agents' observations
        ``[n_live, n]``."""
        rows = self._agent_start[live] + observations
        return rows if self.n == 1 else rows * self.n + self._run

    def sync_scalars(self) -> None:
        """Write the runs' scalars back into their learners (as floats)."""
        for i, learner in enumerate(self.learners):
            learner.scalars = {key: float(self.arrays[key][i]) for key in learner.scalars}

    def release(self) -> None:
        """Give every learner its arrays, scalars, counters and budget (the first learner's, which
        kept them for all)."""
        first, n = self.learners[0], self.n
        if n > 1:
            for i, learner in enumerate(self.learners):
                learner.arrays = {key: self.arrays[key][i::n].copy() for key in first.arrays}
                learner.num_timesteps = first.num_timesteps
                learner.num_episodes = first.num_episodes
                learner.budget = first.budget
        self.sync_scalars()


# -- the draws --------------------------------------------------------------------------------
def episode_seed(uniform: float) -> int:
    """Return the episode seed drawn as the double ``uniform`` in ``[0, 1)``."""
    return int(uniform * EPISODE_SEEDS)


class DirectDraws:
    """Take one run's draws from its generator as they are needed."""

    def __init__(self, generator: np.random.Generator) -> None:
        self.generator = generator

    def take(self, k: int) -> np.ndarray:
        """Return ``[k, 1]`` the generator's next ``k`` doubles."""
        return self.generator.random((k, 1))


def draw_block(rng: np.random.Generator, out: np.ndarray) -> np.ndarray:
    """Fill ``out`` with the generator's next ``out.size`` doubles: the same numbers, and the same
    generator state after, as that many successive calls ``rng.random()`` (each double is one
    64-bit word, drawn in order), whatever the calls' shapes."""
    return rng.random(out=out)


class SeedStreams:
    """Read the doubles every run's generator gives, in order, ahead in blocks for all runs.

    ``total`` is how many doubles each generator gives in all: no more are drawn, so every
    generator ends in its separate run's state. About ``BLOCK_DOUBLES`` are drawn at a time (at
    least ``longest`` per run, the longest take), and held position by position
    (``[position, run]``): every run takes as many doubles as the others at every step, so a
    step's are one contiguous block.
    """

    def __init__(self, generators: list[np.random.Generator], total: int, longest: int) -> None:
        self.generators, self.remaining = generators, total
        width = min(max(longest, BLOCK_DOUBLES // len(generators)), total)
        self.drawn = np.empty((len(generators), width))  # each generator fills its row
        self.ahead = np.empty((0, len(generators)))  # [positions, runs], none drawn yet
        self.start = 0

    def take(self, k: int) -> np.ndarray:
        """Return ``[k, n_runs]`` each run's next ``k`` doubles (a view, valid until the next
        take)."""
        if self.ahead.shape[0] - self.start < k:
            kept = self.ahead[self.start :]
            count = min(self.drawn.shape[1] - kept.shape[0], self.remaining)
            for rng, row in zip(self.generators, self.drawn[:, :count], strict=True):
                draw_block(rng, row)
            ahead = np.empty((kept.shape[0] + count, len(self.generators)))  # C order
            ahead[: kept.shape[0]] = kept
            ahead[kept.shape[0] :] = self.drawn[:, :count].T
            self.ahead = ahead
            self.start, self.remaining = 0, self.remaining - count
        taken = self.ahead[self.start : self.start + k]
        self.start += k
        return taken


def draws_for(runs: Runs, source: EpisodeSource, budget: Budget) -> DirectDraws | SeedStreams:
    """Return the draws of ``runs``: read ahead when every episode's length is known, else taken
    as needed (then one run only: a ValueError otherwise)."""
    if source.episode_length is None:
        if runs.n != 1:
            raise ValueError("runs: episodes of unknown length are learned one run at a time")
        return DirectDraws(runs.generators[0])
    lengths = budget.episode_lengths(source.episode_length)
    per_step = 2 * len(runs.learners[0].layout.agents)
    return SeedStreams(runs.generators, len(lengths) + per_step * sum(lengths), per_step)


# -- the episode sources ----------------------------------------------------------------------
class EpisodeSource(Protocol):
    """Give :func:`learn_runs` its episodes: each live agent's flat observation index per run
    (``[n_live, n_runs]``, agent-major) in, the actions in the same layout out."""

    episode_length: int | None
    """Every episode's length when it is fixed (then draws are read ahead), else None."""
    live: np.ndarray
    """Indices of the agents acting at the next step."""
    observations: np.ndarray
    """``[n_live, n_runs]`` the live agents' flat observations for the next step."""

    def reset(self, seeds: list[int]) -> None:
        """Start every run's next episode, run ``i`` with the episode seed ``seeds[i]``."""
        ...

    def step(self, actions: np.ndarray) -> Step:
        """Step every run with the live agents' flat ``actions [n_live, n_runs]``."""
        ...


@dataclass(frozen=True)
class Step:
    """Hold what an episode source returns for one step of every run.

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
    """Run the episodes of one PettingZoo ``ParallelEnv`` with discrete spaces, for one run.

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
        """Return the indices (in the layout's agent order) of the agents acting at the next
        step."""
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
        """Return the live agents' flat observations for the next step, ``[n_live, 1]``."""
        return self._flat[:, None]


class RobotRuns:
    """Run the episodes of ``n_runs`` separate hexapod envs, their robots stepped as one batch.

    Run ``i`` is what the env gives when it is reset with run ``i``'s episode seeds: every
    episode starts the robots with ``init`` (what the env's reset passes its robots: None for the
    configured start) and lasts ``max_cycles`` steps; every agent gets its robot's reward. Each
    robot draws its random numbers (a random start, action failures, slip, physical noise) from
    a generator seeded with its episode seed, as its env would from its own.

    ``returns`` collects every finished episode's return per run; with ``record_steps``,
    ``outcomes`` collects every step's ``(reward, clicks, fallen)`` per run (arrays ``[n_runs]``).
    """

    def __init__(
        self, robots: Robots, max_cycles: int, init: Any, record_steps: bool = False
    ) -> None:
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
        self.record_steps = record_steps
        self.outcomes: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []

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
            reward, clicks, fallen = (
                np.array([x]) for x in self.robots.step_one(joint, self._generators)
            )
        else:
            outcome = self.robots.step(actions.T, self._generators)
            reward, clicks, fallen = outcome.reward, outcome.clicks, outcome.fallen
        if self.record_steps:
            self.outcomes.append((reward, clicks, fallen))
        self._return += reward
        self._steps += 1
        finished = self._steps == self.episode_length
        if finished:
            self.returns.append(self._return.copy())
        observations = self._observe()
        rewards = np.broadcast_to(reward, observations.shape)
        return Step(rewards, observations, self._terminal, finished)

    def _observe(self) -> np.ndarray:
        """Read ``[n_legs, n_runs]`` every leg's observation index (agent-major, C order)."""
        self.observations = self.robots.observe_index().T.copy()
        return self.observations

    def check_idle(self) -> None:
        """Raise if the robots drew random numbers though they said they would not (batched
        runs would then differ from separate ones)."""
        if self._idle.bit_generator.state != self._idle_state:
            raise RuntimeError("the robots drew random numbers: batched runs would differ")

    def team_returns(self, n_agents: int) -> np.ndarray:
        """Return ``[n_runs, finished episodes]`` each run's ``Episode.team_return`` of every
        finished episode, rounded as a separate run's (numpy's mean of the list of the
        ``n_agents`` equal returns, whose rounding a mean over an array axis need not share)."""
        returns = np.stack(self.returns, 1) if self.returns else np.empty((self.n_runs, 0))
        values, inverse = np.unique(returns, return_inverse=True)
        means = np.array([np.mean([value] * n_agents) for value in values.tolist()])
        return means[inverse].reshape(returns.shape)
