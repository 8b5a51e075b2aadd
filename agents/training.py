"""The one learning loop of the tabular learners: ``n`` runs of one learner class, in lockstep.

:func:`learn_runs` is what ``TabularLearner.learn`` runs (one run, on the env it is given) and
what :func:`agents.batched.learn_seeds` runs (one run per seed, on robots stepped as one batch).
Each run is exactly what its learner's own ``learn()`` would be:

- every episode starts with one double drawn from the run's generator, the env's reset seed
  (:func:`episode_seed`); every step then draws ``random((2, n_live))`` from it (the
  epsilon-greedy numbers of the live agents); nothing else is drawn;
- the acting, exploration and update are the learner class's own (``greedy_actions``,
  ``explore``, ``update_stacked``), on the runs' arrays stacked together (:class:`Runs`);
- the budget (steps or episodes) and the exploration schedule span the whole call.

Callbacks see the env's own transitions; where runs are batched over seeds there are none, and
only the progress bar is offered.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np

from agents.callbacks import Callback, CallbackList, ProgressBarCallback
from agents.episodes import Step
from hexapod_envs import validation as check

if TYPE_CHECKING:
    from agents.base import TabularLearner

EPISODE_SEEDS = 2**31 - 1
"""Episode seeds are drawn from ``[0, EPISODE_SEEDS)``."""

BLOCK_DOUBLES = 1 << 20
"""At most this many exploration numbers are drawn ahead for a batch of runs (8 MiB)."""


def episode_seed(uniform: float) -> int:
    """The episode seed drawn as the double ``uniform`` in ``[0, 1)``."""
    return int(uniform * EPISODE_SEEDS)


@dataclass(frozen=True)
class Budget:
    """The budget of a ``learn()`` run: ``total`` steps or episodes (``unit``), ``elapsed`` of
    them so far. A learner's ``budget`` is the one of its current (or last) ``learn()`` call;
    its exploration schedule reads ``progress``."""

    unit: str
    """``"steps"`` or ``"episodes"`` (``"generations"`` for the GA)."""
    total: int
    elapsed: int = 0

    @property
    def progress(self) -> float:
        """The elapsed fraction of the budget, in ``[0, 1]``."""
        return self.elapsed / self.total

    @property
    def spent(self) -> bool:
        return self.elapsed >= self.total

    def advanced(self) -> Budget:
        """The budget one unit later."""
        return Budget(self.unit, self.total, self.elapsed + 1)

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

    def to_saved(self) -> list:
        """The budget as JSON: ``[unit, total, elapsed]``."""
        return [self.unit, self.total, self.elapsed]

    @classmethod
    def from_saved(cls, saved: Any) -> Budget:
        """The budget of :meth:`to_saved`'s list, checked (a ValueError says what is wrong)."""
        if not isinstance(saved, list) or len(saved) != 3:
            raise ValueError(f"budget: expected [unit, total, elapsed], got {saved!r:.80}")
        unit, total, elapsed = saved
        check.choice("budget unit", unit, ("steps", "episodes"))
        total = check.integer("budget total", total, 1)
        return cls(unit, total, check.integer("budget elapsed", elapsed, 0, total))

    def episode_lengths(self, length: int) -> list[int]:
        """The length of every episode this budget runs when every episode lasts ``length``
        steps (the last may be cut short by a step budget)."""
        if self.unit == "episodes":
            return [length] * self.total
        full, rest = divmod(self.total, length)
        return [length] * full + ([rest] if rest else [])


def callback_of(
    callbacks: Callback | Sequence[Callback] | None,
    progress_bar: bool,
    bar: type[ProgressBarCallback] = ProgressBarCallback,
) -> CallbackList:
    """One callback of ``callbacks`` (one, a list or None) and a progress bar (a ``bar``) if
    asked for."""
    if callbacks is None:
        callbacks = []
    elif isinstance(callbacks, Callback):
        callbacks = [callbacks]
    check.flag("progress_bar", progress_bar)
    return CallbackList([*callbacks, *([bar()] if progress_bar else [])])


class EpisodeSource(Protocol):
    """Episodes for :func:`learn_runs` (see :mod:`agents.episodes`)."""

    episode_length: int | None
    """Every episode's length when it is fixed (then draws are read ahead), else None."""
    live: np.ndarray
    """Indices of the agents acting at the next step."""
    observations: np.ndarray
    """``[n_live, n_runs]`` the live agents' flat observations for the next step."""

    def reset(self, seeds: list[int]) -> None: ...

    def step(self, actions: np.ndarray) -> Step: ...


class Runs:
    """The learned arrays of ``n`` learners of one class, stacked for one update per round.

    ``arrays`` holds every array of ``initial_arrays`` over the runs' rows interleaved (row ``r``
    of run ``i`` at ``r * n + i``, so that runs in the same state touch neighbouring memory) and
    every scalar of ``initial_scalars`` as an ``[n]`` array. One run's arrays are its learner's
    own (updated in place). :meth:`release` hands every learner its arrays back.
    """

    def __init__(self, learners: Sequence[TabularLearner]) -> None:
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
        """``[n_live, n]``: the stacked rows of the live agents' observations ``[n_live, n]``."""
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


class DirectDraws:
    """One run's draws, taken from its generator as they are needed."""

    def __init__(self, generator: np.random.Generator) -> None:
        self.generator = generator

    def take(self, k: int) -> np.ndarray:
        """``[k, 1]``: the generator's next ``k`` doubles."""
        return self.generator.random((k, 1))


def draw_block(rng: np.random.Generator, out: np.ndarray) -> np.ndarray:
    """Fill ``out`` with the generator's next ``out.size`` doubles: the same numbers, and the same
    generator state after, as that many successive calls ``rng.random()`` (each double is one
    64-bit word, drawn in order), whatever the calls' shapes."""
    return rng.random(out=out)


class SeedStreams:
    """The doubles every run's generator gives, in order, read ahead in blocks for all runs.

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
        """``[k, n_runs]``: each run's next ``k`` doubles (a view, valid until the next take)."""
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


def _draws(runs: Runs, source: EpisodeSource, budget: Budget) -> DirectDraws | SeedStreams:
    if source.episode_length is None:
        if runs.n != 1:
            raise ValueError("runs: episodes of unknown length are learned one run at a time")
        return DirectDraws(runs.generators[0])
    lengths = budget.episode_lengths(source.episode_length)
    per_step = 2 * len(runs.learners[0].layout.agents)
    return SeedStreams(runs.generators, len(lengths) + per_step * sum(lengths), per_step)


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
    draws = _draws(runs, source, budget)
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
            actions = learner.explore(greedy, draw[0], draw[1], n_actions[live])
            step = source.step(actions)
            next_rows = runs.rows(step.next_observations, live)
            learner.update_stacked(
                runs.arrays, live, rows, actions, step.rewards, next_rows, step.terminal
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
