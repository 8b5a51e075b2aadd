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
copied. Acting is the class's own ``_greedy_rows`` and ``_explore`` on the stacked rows. The
robots are one :class:`RobotBatch` over the env's own model, reset by hand at every episode (as
``learn()`` resets its env), which no autoresetting vector env does per robot and per seed.

Randomness. Each seed's generator is consumed exactly as its separate run consumes it: per
episode one ``integers`` draw (the env's reset seed), then per step one ``random((2, n_agents))``.
Doubles are drawn one 64-bit word each, in order, so one block ``random((T, 2, n_agents))`` after
the episode's ``integers`` draw gives the same numbers and leaves the same state as T successive
calls (:func:`draw_block`): two generator calls per seed and episode.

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
from numbers import Integral
from typing import Any

import numpy as np

from agents.base import Budget, TabularLearner
from agents.q_learning import CooperativeQ, DistributedQ, HystereticQ, IndependentQ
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
    """Fill ``out [T, 2, n_agents]`` with the exploration numbers of the next T steps.

    The same numbers, and the same generator state after, as T calls ``rng.random((2, n_agents))``
    (each double is one 64-bit word, drawn in order).
    """
    return rng.random(out=out)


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
    seeds = _check_seeds(seeds)
    if "seed" in hyperparameters:
        raise ValueError("seed: give the seeds as `seeds`, not as a hyperparameter")
    parallel = _parallel_env(env)
    problem = _nondeterminism(parallel.config)
    if problem is not None:
        raise ValueError(problem)
    start = _start(parallel.model, reset_options)
    learners = [cls(parallel, seed=seed, **hyperparameters) for seed in seeds]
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
        self.seeds = np.arange(n)[:, None]  # [N, 1]
        self.rounds = [  # per round: its agents, how many, and (no termination) its terminal flags
            (_columns(at), at.size, np.zeros(n * at.size, dtype=bool)) for at in stacked._rounds
        ]
        self.robots = RobotBatch(model, n)
        self.idle = np.random.default_rng(0)  # never drawn from: the env is deterministic
        self.idle_state = self.idle.bit_generator.state
        n_agents = stacked._agent_start.size
        self.block = max(1, min(max_cycles, BLOCK_DOUBLES // (n * 2 * n_agents)))
        self.draws = np.empty((n, self.block, 2, n_agents))  # each seed's block is contiguous
        self.returns = np.zeros(n)  # the current episode's, per robot
        self.finished: list[np.ndarray] = []  # the returns of every finished episode

    def run(self, budget: Budget) -> None:
        """Learn for ``budget``, as ``learn()`` does, then hand each learner its arrays back."""
        stacked = self.stacked
        stacked.budget = budget
        timesteps = episodes = 0
        while stacked.budget.elapsed < budget.total:
            length = self.max_cycles
            if budget.unit == "steps":
                length = min(length, budget.total - stacked.budget.elapsed)
            self._episode(length, budget.unit == "steps")
            timesteps += length
            if length == self.max_cycles:  # the episode ended (else the budget stopped it)
                episodes += 1
                self.finished.append(self.returns.copy())
                if budget.unit == "episodes":
                    stacked._advance()
        if self.idle.bit_generator.state != self.idle_state:
            raise RuntimeError("the env drew random numbers: batched runs would differ")
        self._unstack(timesteps, episodes)

    def _episode(self, length: int, step_budget: bool) -> None:
        self._reset(self._draw(min(self.block, length), new_episode=True))
        for t in range(length):
            at = t % self.block
            if at == 0 and t > 0:
                self._draw(min(self.block, length - t), new_episode=False)
            self._step(self.explore[at].transpose(1, 0, 2))
            if step_budget:
                self.stacked._advance()

    def _draw(self, steps: int, new_episode: bool) -> list[int]:
        """Each seed's draws in its generator's order: the episode's env seed (when the episode
        begins; returned), then the exploration numbers of the next ``steps`` steps."""
        block = self.draws[:, :steps]
        seeds = []
        for learner, out in zip(self.learners, block, strict=True):
            if new_episode:
                seeds.append(learner._episode_seed())
            draw_block(learner.rng, out)
        self.explore = np.ascontiguousarray(block.transpose(1, 2, 0, 3))  # [steps, 2, N, agents]
        return seeds

    def _reset(self, seeds: list[int]) -> None:
        """Start the robots as their envs would, reset with the episode's ``seeds``."""
        if self.start is not None:
            self.robots.reset(self.idle, self.start)
        else:  # each robot draws its start from its own episode's generator, as its env does
            mask = np.zeros(len(self.learners), dtype=bool)
            for i, seed in enumerate(seeds):
                mask[i] = True
                self.robots.reset(np.random.default_rng(seed), "random", mask)
                mask[i] = False
        self.rows = self._rows(self.robots.observe_index())
        self.returns[:] = 0.0

    def _step(self, draw: np.ndarray) -> None:
        """One step of every robot (``draw [N, 2, n_agents]``) and one update per round for all
        seeds."""
        stacked, rows = self.stacked, self.rows
        actions = stacked._explore(stacked._greedy_rows(rows), draw, stacked._agent_n_actions)
        reward = self.robots.step(actions, self.idle).reward
        self.returns += reward
        self.rows = next_rows = self._rows(self.robots.observe_index())
        for at, size, terminal in self.rounds:
            stacked._update_rows(
                rows[:, at].ravel(),
                actions[:, at].ravel(),
                np.repeat(reward, size),  # every leg gets its robot's reward
                next_rows[:, at].ravel(),
                terminal,
            )

    def _rows(self, observations: np.ndarray) -> np.ndarray:
        """``[N, n_agents]``: the stacked rows of every seed's agents' observations."""
        return (self.stacked._agent_start + observations) * len(self.learners) + self.seeds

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


def _columns(at: np.ndarray) -> slice | np.ndarray:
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


def _check_seeds(seeds: Any) -> list[int]:
    if isinstance(seeds, (str, bytes, Mapping)) or not isinstance(seeds, Iterable):
        raise ValueError(f"seeds: expected a sequence of integers >= 0, got {seeds!r}")
    seeds = list(seeds)
    bad = [s for s in seeds if not isinstance(s, Integral) or isinstance(s, bool) or s < 0]
    if not seeds or bad:
        raise ValueError(
            f"seeds: expected a non-empty sequence of integers >= 0, got {seeds!r}"
            + (f" (bad: {bad})" if bad else "")
        )
    return [int(s) for s in seeds]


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
