"""Tabular learners batched over seeds: N independent ``learn()`` runs in lockstep.

:func:`learn_seeds` learns N learners of one class and one set of hyperparameters, seeded
``seeds``, on N robots stepped as one batch, and returns N ordinary learners whose arrays,
counters and generator states are bit for bit those of N separate runs::

    env = HexapodParallelEnv(**env_kwargs)
    [learner_cls(env, seed=s, **hyperparameters).learn(env, steps=...) for s in seeds]

:func:`learn_seeds_with_returns` also gives each run's per-episode team returns, those its
``CurveRecorder`` would record (the learning curve of a sweep row), and :func:`batchable` says
beforehand whether a learner and env are batched (the checks ``learn_seeds`` makes).

How. The update rules already work on stacked rows (:mod:`agents.base`), so the N learners'
arrays are stacked once more, interleaved over the seeds (``[n_rows * N, n_columns]``, row ``r``
of seed ``i`` at ``r * N + i``, so that seeds in the same state touch neighbouring memory), and the
learner class's own ``_update_rows`` runs once per round for every seed at once: no update rule is
copied. Acting is the class's own ``_greedy_rows`` and ``_explore`` on the stacked rows. Rows,
actions and draws of a step are laid out agent-major (``[n_agents, N]``), so that every array
operation runs along the seeds rather than along a row of six agents. The robots are one
:class:`RobotBatch` over the env's own model, reset by hand at every episode (as ``learn()``
resets its env), which no autoresetting vector env does per robot and per seed.

Randomness. Each seed's generator is consumed exactly as its separate run consumes it: per
episode one double (the env's reset seed, :func:`agents.base.episode_seed`), then per step one
``random((2, n_agents))``. Doubles are drawn one 64-bit word each, in order, so the whole run of a
seed is one stream of doubles whose length the budget fixes: :class:`SeedStreams` reads it ahead
in blocks, a few generator calls per seed for the whole run.

Scope. Identity needs the env to be deterministic given the actions (``p_fail=0``,
``slip_std=0``: the env's generator is then never drawn from while stepping) and episodes of
equal length (``terminate_on_fall=False``); other settings raise ValueError, as do learners other
than the four of :data:`LEARNERS` (subclasses included: they may change the update rule). Random
starts (``init="random"``, the Cruse preset) are supported: each robot starts from the draw its
separate env makes from that episode's seed. On the hexapod every leg of a robot gets the robot's
reward, so updating in rounds always equals the separate learner's choice between one round and
rounds (:meth:`TabularLearner._update_rounds`): when no agent reads a row another one writes, the
order does not matter, and ``DistributedQ``'s reward bound moves the same way.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from typing import Any

import numpy as np

from agents.base import Budget, TabularLearner, episode_seed
from agents.q_learning import CooperativeQ, DistributedQ, HystereticQ, IndependentQ
from hexapod_envs import validation as check
from hexapod_envs.config import HexapodConfig
from hexapod_envs.model import HexapodModel
from hexapod_envs.parallel import HexapodParallelEnv
from hexapod_envs.presets import PRESETS
from hexapod_envs.simulator import RobotBatch

LEARNERS: dict[str, type[TabularLearner]] = {
    cls.name: cls for cls in (CooperativeQ, IndependentQ, DistributedQ, HystereticQ)
}
"""The learners whose update rules are known to act row by row (so they batch over seeds)."""

BLOCK_DOUBLES = 1 << 20
"""At most this many exploration numbers are drawn ahead for the whole batch (8 MiB)."""


class SeedStackedDistributedQ(DistributedQ):
    """:class:`DistributedQ` over seed-stacked arrays: one reward bound ``reward_low`` per seed.

    ``scalars["reward_low"]`` is ``[N]``; stacked row ``r * N + i`` belongs to seed ``i``.
    """

    def _reward_low(self, rewards: np.ndarray, rows: np.ndarray) -> np.ndarray:
        seed = rows % self.scalars["reward_low"].size
        low = self.scalars["reward_low"]
        if self.reward_min is None:
            np.minimum.at(low, seed, rewards)
        else:
            super()._reward_low(rewards, rows)  # checks the rewards against reward_min
        return low[seed]


STACKED: dict[type[TabularLearner], type[TabularLearner]] = {DistributedQ: SeedStackedDistributedQ}
"""The seed-stacked variant of a learner class that keeps per-learner scalars."""


def draw_block(rng: np.random.Generator, out: np.ndarray) -> np.ndarray:
    """Fill ``out`` with the generator's next ``out.size`` doubles: the same numbers, and the same
    generator state after, as that many successive calls ``rng.random()`` (each double is one
    64-bit word, drawn in order), whatever the calls' shapes."""
    return rng.random(out=out)


class SeedStreams:
    """The doubles every seed's generator gives, in order, read ahead in blocks for all seeds.

    ``total`` is how many doubles each generator gives in all: no more are drawn, so every
    generator ends in its separate run's state. About ``BLOCK_DOUBLES`` are drawn at a time (at
    least ``longest`` per seed, the longest take), and held position by position
    (``[position, seed]``): every seed takes as many doubles as the others at every step, so a
    step's are one contiguous block.
    """

    def __init__(self, generators: list[np.random.Generator], total: int, longest: int) -> None:
        self.generators, self.remaining = generators, total
        width = min(max(longest, BLOCK_DOUBLES // len(generators)), total)
        self.drawn = np.empty((len(generators), width))  # each generator fills its row
        self.ahead = np.empty((0, len(generators)))  # [positions, seeds], none drawn yet
        self.start = 0

    def take(self, k: int) -> np.ndarray:
        """``[k, n_seeds]``: each seed's next ``k`` doubles (a view, valid until the next take)."""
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


def learn_seeds(
    learner: str | type[TabularLearner],
    env: str | Mapping[str, Any] | HexapodParallelEnv,
    seeds: Iterable[int],
    *,
    episodes: int | None = None,
    steps: int | None = None,
    reset_options: Mapping[str, Any] | None = None,
    **hyperparameters: Any,
) -> list[TabularLearner]:
    """Learn one learner per seed, in lockstep; see the module docstring for what is identical.

    Args:
        learner: a learner class or name from :data:`LEARNERS`.
        env: a preset name (``"Kafka"``, ``"Cruse"``, ...), the keyword arguments of
            :class:`HexapodParallelEnv` (``max_cycles`` included), or such an env (only its
            model, spaces and ``max_cycles`` are read): the env each separate run learns on.
        seeds: one learner per seed (integers >= 0).
        episodes, steps: the budget of every run (exactly one), as ``learn()``.
        reset_options: as ``learn()``'s (only ``"init"``), given to every episode's reset.
        hyperparameters: the learner's keyword arguments (``share``, ``gamma``, ``exploration``,
            ...), the same for every seed.

    Returns:
        The learners, in the order of ``seeds``.
    """
    return _lockstep(learner, env, seeds, episodes, steps, reset_options, hyperparameters).learners


def learn_seeds_with_returns(
    learner: str | type[TabularLearner],
    env: str | Mapping[str, Any] | HexapodParallelEnv,
    seeds: Iterable[int],
    *,
    episodes: int | None = None,
    steps: int | None = None,
    reset_options: Mapping[str, Any] | None = None,
    **hyperparameters: Any,
) -> tuple[list[TabularLearner], np.ndarray]:
    """:func:`learn_seeds`, and each run's team returns ``[len(seeds), finished episodes]``.

    Row ``i`` is bit for bit what a ``CurveRecorder`` given to seed ``i``'s separate ``learn()``
    records as ``episode_return`` (an episode cut short by a step budget is not counted).
    """
    lockstep = _lockstep(learner, env, seeds, episodes, steps, reset_options, hyperparameters)
    return lockstep.learners, lockstep.team_returns()


def batchable(learner: Any, env: Any) -> bool:
    """Whether :func:`learn_seeds` batches ``learner`` on ``env`` (as it takes them), by the checks
    it makes: a learner of :data:`LEARNERS`, and an env that is a :class:`HexapodParallelEnv`
    deterministic given the actions (``p_fail=0``, ``slip_std=0``, ``terminate_on_fall=False``).

    Any other learner or env object is simply not batched; a bad preset name or bad env options
    raise ValueError, as in ``learn_seeds``.
    """
    if _learner_problem(learner) is not None:
        return False
    if not isinstance(env, (str, Mapping)) and type(env) is not HexapodParallelEnv:
        return False
    return _nondeterminism(_parallel_env(env).config) is None


def _lockstep(
    learner: Any,
    env: Any,
    seeds: Any,
    episodes: int | None,
    steps: int | None,
    reset_options: Any,
    hyperparameters: dict[str, Any],
) -> Lockstep:
    """Check every argument, then learn: the :class:`Lockstep` that ran."""
    cls = _learner_class(learner)
    budget = Budget.of(episodes, steps, "learn_seeds")
    seeds = check.seeds("seeds", seeds)
    if "seed" in hyperparameters:
        raise ValueError("seed: give the seeds as `seeds`, not as a hyperparameter")
    parallel = _parallel_env(env)
    problem = _nondeterminism(parallel.config)
    if problem is not None:
        raise ValueError(problem)
    start = _start(parallel.model, reset_options)
    first = cls(parallel, seed=seeds[0], **hyperparameters)
    learners = [first] + [first.reseeded(seed) for seed in seeds[1:]]
    stacked = STACKED.get(cls, cls)(parallel, **hyperparameters)
    lockstep = Lockstep(stacked, learners, parallel.model, parallel.max_cycles, start)
    lockstep.run(budget)
    return lockstep


class Lockstep:
    """N learners of one class on N robots, stepped together; see :func:`learn_seeds`.

    ``stacked``: a learner of the class (its seed-stacked variant, :data:`STACKED`) made with the
    same hyperparameters; it receives the N learners' stacked arrays and does every update.
    ``start``: every episode's initial zones, None for a random start.

    Each robot's return in the current episode is summed as its separate run sums each agent's
    (every agent gets the robot's reward), and kept when the episode ends (:meth:`team_returns`).
    """

    def __init__(
        self,
        stacked: TabularLearner,
        learners: list[TabularLearner],
        model: HexapodModel,
        max_cycles: int,
        start: np.ndarray | None,
    ) -> None:
        self.stacked, self.learners, self.start = stacked, learners, start
        self.max_cycles = max_cycles
        n = len(learners)
        stacked.arrays = {  # row r of seed i at r * n + i
            key: np.stack([each.arrays[key] for each in learners], 1).reshape(-1, *array.shape[1:])
            for key, array in stacked.arrays.items()
        }
        stacked.scalars = {
            key: np.array([each.scalars[key] for each in learners]) for key in stacked.scalars
        }
        stacked.rng = None  # every draw comes from a seed's own generator
        self.seeds = np.arange(n)
        self.agent_start = stacked._agent_start[:, None]  # [n_agents, 1]
        n_actions = stacked._agent_n_actions
        uniform = (n_actions == n_actions[0]).all()
        self.n_actions = int(n_actions[0]) if uniform else n_actions[:, None]
        self.rounds = [  # per round: its agents, how many, and (no termination) its terminal flags
            (_agent_slice(at), at.size, np.zeros(n * at.size, dtype=bool)) for at in stacked._rounds
        ]
        self.n_agents = stacked._agent_start.size
        self.one_round = [(slice(None), self.n_agents, np.zeros(n * self.n_agents, dtype=bool))]
        self.robots = RobotBatch(model, n)
        self.idle = np.random.default_rng(0)  # never drawn from: the env is deterministic
        self.idle_state = self.idle.bit_generator.state
        self.returns = np.zeros(n)  # the current episode's, per robot
        self.finished: list[np.ndarray] = []  # the returns of every finished episode

    def run(self, budget: Budget) -> None:
        """Learn for ``budget``, as ``learn()`` does, then hand each learner its arrays back."""
        stacked = self.stacked
        stacked.budget = budget
        lengths = self._episode_lengths(budget)
        per_step = 2 * self.n_agents
        self.streams = SeedStreams(
            [learner.rng for learner in self.learners],
            total=len(lengths) + per_step * sum(lengths),
            longest=per_step,
        )
        episodes = 0
        for length in lengths:
            self._episode(length, budget.unit == "steps")
            if length == self.max_cycles:  # the episode ended (else the budget stopped it)
                episodes += 1
                self.finished.append(self.returns.copy())
                if budget.unit == "episodes":
                    stacked._advance()
        if self.idle.bit_generator.state != self.idle_state:
            raise RuntimeError("the env drew random numbers: batched runs would differ")
        self._unstack(sum(lengths), episodes)

    def _episode_lengths(self, budget: Budget) -> list[int]:
        """The length of every episode ``learn()`` runs for ``budget`` (the last one may be cut
        short by a step budget): episodes never end early here."""
        if budget.unit == "episodes":
            return [self.max_cycles] * budget.total
        full, rest = divmod(budget.total, self.max_cycles)
        return [self.max_cycles] * full + ([rest] if rest else [])

    def _episode(self, length: int, step_budget: bool) -> None:
        self._reset(self.streams.take(1)[0])
        shape = (2, self.n_agents, len(self.learners))
        for _ in range(length):
            self._step(self.streams.take(2 * self.n_agents).reshape(shape))
            if step_budget:
                self.stacked._advance()

    def _reset(self, seed_draws: np.ndarray) -> None:
        """Start the robots as their envs would, reset with the episode seeds drawn as
        ``seed_draws [N]``."""
        if self.start is not None:
            self.robots.reset(self.idle, self.start)
        else:  # each robot draws its start from its own episode's generator, as its env does
            mask = np.zeros(len(self.learners), dtype=bool)
            for i, seed in enumerate(map(episode_seed, seed_draws.tolist())):
                mask[i] = True
                self.robots.reset(np.random.default_rng(seed), "random", mask)
                mask[i] = False
        self.rows = self._rows(self.robots.observe_index())
        self.returns[:] = 0.0

    def _step(self, draw: np.ndarray) -> None:
        """One step of every robot (``draw [2, n_agents, N]``: each agent's exploration numbers)
        and one update per round for all seeds."""
        stacked, rows = self.stacked, self.rows
        greedy = stacked._greedy_rows(rows)
        actions = stacked._explore(greedy, draw[0], draw[1], self.n_actions)
        if len(self.learners) == 1:  # one robot: the scalar step, without array overhead
            joint = int(actions[:, 0] @ self.robots.model.action_radix)  # encode_action, of one
            reward = np.array([self.robots.step_one(joint, self.idle)[0]])
        else:
            reward = self.robots.step(actions.T, self.idle).reward
        self.returns += reward
        self.rows = next_rows = self._rows(self.robots.observe_index())
        for at, size, terminal in self._rounds(rows, next_rows):
            stacked._update_rows(
                rows[at].ravel(),
                actions[at].ravel(),
                np.concatenate((reward,) * size),  # every leg gets its robot's reward
                next_rows[at].ravel(),
                terminal,
            )

    def _rounds(self, rows: np.ndarray, next_rows: np.ndarray) -> list[tuple]:
        """This step's update rounds. One seed takes its separate learner's choice, one round
        where that suffices (in most steps; fewer array operations); many seeds always take the
        learner's rounds, which give the same result (see the module docstring)."""
        one_seed = len(self.learners) == 1
        if one_seed and self.stacked._one_round_suffices(rows.ravel(), next_rows.ravel()):
            return self.one_round
        return self.rounds

    def _rows(self, observations: np.ndarray) -> np.ndarray:
        """``[n_agents, N]``: the stacked rows of every agent's observation ``[N, n_agents]`` in
        every seed. Agent-major, so that every array operation runs along the seeds."""
        agents_first = observations.T.copy()  # C order
        return (self.agent_start + agents_first) * len(self.learners) + self.seeds

    def team_returns(self) -> np.ndarray:
        """``[N, finished episodes]``: each run's ``Episode.team_return`` of every finished episode.

        That is numpy's mean of the list of the agents' (equal) returns, whose rounding a mean over
        an axis of an array need not share; so it is taken as the separate run takes it, once per
        distinct return.
        """
        returns = np.stack(self.finished, 1) if self.finished else np.empty((len(self.learners), 0))
        values, inverse = np.unique(returns, return_inverse=True)
        n_agents = self.stacked._agent_start.size
        means = np.array([np.mean([value] * n_agents) for value in values.tolist()])
        return means[inverse].reshape(returns.shape)

    def _unstack(self, timesteps: int, episodes: int) -> None:
        stacked, n = self.stacked, len(self.learners)
        for i, learner in enumerate(self.learners):
            learner.arrays = {key: array[i::n].copy() for key, array in stacked.arrays.items()}
            learner.scalars = {key: float(value[i]) for key, value in stacked.scalars.items()}
            learner.num_timesteps += timesteps
            learner.num_episodes += episodes
            learner.budget = stacked.budget


def _agent_slice(at: np.ndarray) -> slice | np.ndarray:
    """A round's agents as a slice when they are consecutive (a view rather than a gather)."""
    if np.array_equal(at, np.arange(at[0], at[0] + at.size)):
        return slice(int(at[0]), int(at[0]) + at.size)
    return at


def _learner_problem(learner: Any) -> str | None:
    """Why ``learner`` is not batched (a ValueError's message), or None."""
    if isinstance(learner, str) and learner in LEARNERS:
        return None
    if isinstance(learner, type) and learner in LEARNERS.values():
        return None
    return (
        f"learner: expected one of {sorted(LEARNERS)} (a name or the class), got {learner!r}; "
        "other learners may not update row by row, so they are not batched over seeds"
    )


def _learner_class(learner: Any) -> type[TabularLearner]:
    problem = _learner_problem(learner)
    if problem is not None:
        raise ValueError(problem)
    return LEARNERS[learner] if isinstance(learner, str) else learner


def _parallel_env(env: Any) -> HexapodParallelEnv:
    """The env of the separate runs: ``env`` itself, or made from a preset name or keywords."""
    if type(env) is HexapodParallelEnv:  # a subclass may step differently
        return env
    if isinstance(env, str):
        if env not in PRESETS:
            raise ValueError(f"env: expected a preset name from {sorted(PRESETS)}, got {env!r}")
        preset = PRESETS[env]
        return HexapodParallelEnv(**{**preset.kwargs, "max_cycles": preset.max_cycles})
    if isinstance(env, Mapping):
        return HexapodParallelEnv(**env)
    raise ValueError(
        "env: expected a preset name, a dict of HexapodParallelEnv arguments or a "
        f"HexapodParallelEnv, got {env!r}"
    )


def _nondeterminism(config: HexapodConfig) -> str | None:
    """Why batched runs would differ from separate ones under ``config`` (a ValueError's message),
    or None."""
    why = {
        "p_fail": "action failures are drawn from each env's own generator at every step",
        "slip_std": "slip is drawn from each env's own generator at every step",
        "terminate_on_fall": "episodes would end at different steps for different seeds",
    }
    for option, allowed in (("p_fail", 0.0), ("slip_std", 0.0), ("terminate_on_fall", False)):
        value = getattr(config, option)
        if value != allowed:
            return (
                f"{option}: learn_seeds needs {option}={allowed!r} ({why[option]}), got {value!r}"
            )
    return None


def _start(model: HexapodModel, reset_options: Any) -> np.ndarray | None:
    """Every episode's initial zones (None: random), as the env resets with ``reset_options``."""
    if reset_options is None:
        return model.init
    if not isinstance(reset_options, Mapping) or set(reset_options) - {"init"}:
        raise ValueError(
            f"reset_options: expected None or a dict with the key 'init', got {reset_options!r}"
        )
    if "init" not in reset_options:
        return model.init
    return model.parse_init(reset_options["init"], "reset_options['init']")
