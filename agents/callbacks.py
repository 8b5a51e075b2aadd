"""Callbacks for :meth:`TabularLearner.learn`, in the shape of Stable-Baselines3's.

``learn()`` calls, in order: :meth:`Callback.init_callback` (the callback gets ``self.learner``),
:meth:`~Callback.on_training_start`, then per environment step :meth:`~Callback.on_step` (after the
learner's update) and per finished episode :meth:`~Callback.on_episode_end`, and finally
:meth:`~Callback.on_training_end`. ``on_step`` and ``on_episode_end`` return False to stop training.

What a callback may read of ``self.learner`` (every learner of :mod:`agents.registry` has them):
``budget`` (:class:`agents.training.Budget`: ``unit``, ``total``, ``elapsed``, ``progress``),
``num_timesteps`` and ``num_episodes`` (over every ``learn`` call), ``p_explore`` (where the
learner explores epsilon-greedily) and ``name``; a tabular learner also its ``arrays`` (updated in
place) and ``layout``, and it may be saved from a callback.

During ``on_step`` the learner's counters (``num_timesteps``, ``p_explore``) still describe the step
just taken: they advance after the callbacks ran. Likewise ``num_episodes`` in ``on_episode_end``.
``on_step`` receives the env's own transition and infos; runs batched over seeds
(:func:`agents.batched.learn_seeds`) have none and take only the progress bar.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

import numpy as np

from agents.episodes import Episode, Transition
from hexapod_envs import validation as check


class Callback:
    """Does nothing; override the hooks you need."""

    learner: Any
    """The learner learning (what a callback may read of it: see the module docstring)."""

    def init_callback(self, learner: Any) -> None:
        self.learner = learner

    def on_training_start(self) -> None:
        """Prepare for a run: ``self.learner.budget`` holds the run's budget (unit and total)."""

    def on_step(self, transition: Transition, infos: dict) -> bool:
        return True

    def on_episode_end(self, episode: Episode) -> bool:
        return True

    def on_training_end(self) -> None:
        pass


class CallbackList(Callback):
    """Several callbacks, called in order; training stops when any of them says so."""

    def __init__(self, callbacks: Iterable[Callback]) -> None:
        self.callbacks = list(callbacks)
        for callback in self.callbacks:
            if not isinstance(callback, Callback):
                raise ValueError(f"callbacks: expected Callback instances, got {callback!r}")

    def init_callback(self, learner: Any) -> None:
        super().init_callback(learner)
        for callback in self.callbacks:
            callback.init_callback(learner)

    def on_training_start(self) -> None:
        for callback in self.callbacks:
            callback.on_training_start()

    def on_step(self, transition: Transition, infos: dict) -> bool:
        # every callback sees every step, even after one of them asked to stop
        return all([callback.on_step(transition, infos) for callback in self.callbacks])

    def on_episode_end(self, episode: Episode) -> bool:
        return all([callback.on_episode_end(episode) for callback in self.callbacks])

    def on_training_end(self) -> None:
        for callback in self.callbacks:
            callback.on_training_end()


class ProgressBarCallback(Callback):
    """A tqdm bar over the run's budget (steps or episodes)."""

    def on_training_start(self) -> None:
        from tqdm.auto import tqdm

        budget = self.learner.budget
        self.unit = budget.unit
        self.bar = tqdm(total=budget.total, unit=budget.unit[:-1], desc=self.learner.name)

    def on_step(self, transition: Transition, infos: dict) -> bool:
        if self.unit == "steps":
            self.bar.update(1)
        return True

    def on_episode_end(self, episode: Episode) -> bool:
        if self.unit == "episodes":
            self.bar.update(1)
        return True

    def on_training_end(self) -> None:
        self.bar.close()


class StopTrainingOnReturn(Callback):
    """Stop once the mean team return of the last ``window`` episodes reaches ``threshold``."""

    def __init__(self, threshold: float, window: int = 1) -> None:
        self.threshold = check.number("threshold", threshold)
        self.window = check.integer("window", window, 1)
        self.returns: list[float] = []

    def on_episode_end(self, episode: Episode) -> bool:
        self.returns.append(episode.team_return)
        recent = self.returns[-self.window :]
        return len(recent) < self.window or float(np.mean(recent)) < self.threshold


class CurveRecorder(Callback):
    """Learning curves: per step the team reward, odometer reading and ``p_explore``; per episode
    the team return and length.

    The team reward / return is the mean over the agents (with a shared reward, the reward itself).
    The odometer is ``infos[agent]["odometer"]`` of the first agent reporting one, ``p_explore`` the
    learner's (NaN where there is none).
    """

    def __init__(self) -> None:
        self.step_reward: list[float] = []
        self.step_odometer: list[float] = []
        self.step_p_explore: list[float] = []
        self.step_episode: list[int] = []
        self.episode_return: list[float] = []
        self.episode_length: list[int] = []
        self._episode = 0

    def on_step(self, transition: Transition, infos: dict) -> bool:
        self.step_reward.append(float(np.mean(list(transition.rewards.values()))))
        readings = [info["odometer"] for info in infos.values() if "odometer" in info]
        self.step_odometer.append(float(readings[0]) if readings else np.nan)
        self.step_p_explore.append(float(getattr(self.learner, "p_explore", np.nan)))
        self.step_episode.append(self._episode)
        return True

    def on_episode_end(self, episode: Episode) -> bool:
        self.episode_return.append(episode.team_return)
        self.episode_length.append(episode.length)
        self._episode += 1
        return True

    def arrays(self) -> dict[str, np.ndarray]:
        """Return every curve as a numpy array (``step_*`` per step, ``episode_*`` per episode)."""
        return {
            "step_reward": np.asarray(self.step_reward),
            "step_odometer": np.asarray(self.step_odometer),
            "step_p_explore": np.asarray(self.step_p_explore),
            "step_episode": np.asarray(self.step_episode, dtype=np.int64),
            "episode_return": np.asarray(self.episode_return),
            "episode_length": np.asarray(self.episode_length, dtype=np.int64),
            "run_odometer": self.run_odometer(),
        }

    def run_odometer(self) -> np.ndarray:
        """Return the odometer over the whole run (the paper's Figure 5, top), assuming it reads 0
        at each reset: each step's reading plus the last readings of the episodes before it."""
        reading = np.asarray(self.step_odometer)
        episode = np.asarray(self.step_episode, dtype=np.int64)
        ends = np.flatnonzero(np.diff(episode, append=-1) != 0)  # the last step of each episode
        carried = np.concatenate([[0.0], np.cumsum(reading[ends])[:-1]])
        return reading + carried[np.searchsorted(ends, np.arange(reading.size))]
