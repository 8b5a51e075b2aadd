"""Any Stable-Baselines3 algorithm as a learner, shared per leg or central (:mod:`agents.deep`).

A learner names its algorithm (and the arguments it starts from) and its view; the base builds the
model, seeds it, runs ``learn`` through SB3 with the callback bridge, and reads the greedy table
back through the policy's deterministic actions::

    class SharedA2C(SharedSB3Learner):      # one A2C shared by every leg
        name = "shared_a2c"
        algorithm = A2C
        defaults = {"gamma": 0.9, "n_steps": 8}

Every keyword argument of the algorithm is a hyperparameter, with ``n_envs``, ``net_arch`` and
``torch_threads``. SB3's own counters (``n_steps``, ``learning_starts``, ``buffer_size``) count
transitions, of which a shared learner makes ``n_legs`` per robot step. SB3 seeds Python's,
numpy's and torch's global generators with a seed the learner draws at every ``learn``;
``act(explore=True)`` samples as the algorithm does. Off-policy algorithms keep their replay
buffer between ``learn`` runs; neither it nor the optimiser's state is saved.
"""

from __future__ import annotations

import inspect
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np
import torch
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.callbacks import BaseCallback

from agents.callbacks import Callback
from agents.deep import (
    CentralDeepLearner,
    DeepHyperparameters,
    DeepLearner,
    SharedDeepLearner,
    Training,
)
from agents.sb3_adapter import HexapodVecEnv

OWN_ARGUMENTS = ("self", "policy", "env", "seed", "device", "policy_kwargs", "_init_setup_model")
"""The algorithm's arguments the base sets itself (not hyperparameters)."""


@dataclass(frozen=True)
class SB3Hyperparameters(DeepHyperparameters):
    """A deep learner's settings and its algorithm's own keyword arguments."""

    algorithm: dict[str, Any] = field(default_factory=dict)
    """The SB3 algorithm's keyword arguments (``learning_rate``, ``gamma``, ...)."""

    @classmethod
    def of(cls, algorithm: type[BaseAlgorithm], kwargs: Mapping[str, Any]) -> SB3Hyperparameters:
        """Split ``kwargs`` into the learner's settings and ``algorithm``'s arguments; an
        unknown name is a ValueError naming it and every known one."""
        own = list(DeepHyperparameters().to_dict())
        keywords = (inspect.Parameter.POSITIONAL_OR_KEYWORD, inspect.Parameter.KEYWORD_ONLY)
        accepted = [
            name
            for name, parameter in inspect.signature(algorithm.__init__).parameters.items()
            if name not in OWN_ARGUMENTS and parameter.kind in keywords
        ]
        unknown = sorted(set(kwargs) - set(own) - set(accepted))
        if unknown:
            raise ValueError(
                f"unknown hyperparameter(s) {unknown}; the hyperparameters are {own + accepted}"
            )
        settings = {k: v for k, v in kwargs.items() if k in own}
        return cls(**settings, algorithm={k: v for k, v in kwargs.items() if k not in own})

    def to_dict(self) -> dict[str, Any]:
        return {**super().to_dict(), **self.algorithm}


class _CallbackBridge(BaseCallback):
    """Shows each batch step that SB3 takes to the learner's callbacks: without it a learner's
    curves would stay empty."""

    def __init__(self, run: Training) -> None:
        super().__init__()
        self.run = run

    def _on_step(self) -> bool:
        return self.run.after_step()


class SB3Learner(DeepLearner):
    """A Stable-Baselines3 algorithm as a learner (see the module docstring); subclass a view,
    :class:`SharedSB3Learner` or :class:`CentralSB3Learner`.

    A subclass sets ``name``, ``algorithm`` (an SB3 class, e.g. ``PPO``) and optionally
    ``defaults`` (the algorithm's arguments it starts from) and ``policy``.
    """

    algorithm: ClassVar[type[BaseAlgorithm]]
    policy: ClassVar[str] = "MlpPolicy"
    defaults: ClassVar[dict[str, Any]] = {}
    file_format: ClassVar[str] = "hexapod-gaits/sb3"
    file_description: ClassVar[str] = "an SB3 learner file"

    @classmethod
    def _hyperparameters(cls, kwargs: Mapping[str, Any]):
        return SB3Hyperparameters.of(cls.algorithm, {**cls.defaults, **kwargs})

    def _build(self, venv: HexapodVecEnv, seed: int) -> None:
        h = self.hyperparameters
        self.sb3 = self.algorithm(
            self.policy,
            venv,
            seed=seed,
            device="cpu",
            policy_kwargs={"net_arch": list(h.net_arch)},
            **h.algorithm,
        )
        """The SB3 model."""

    def _network(self) -> torch.nn.Module:
        return self.sb3.policy

    def _policy_actions(self, inputs: np.ndarray, explore: bool) -> np.ndarray:
        self.sb3.policy.set_training_mode(False)
        actions, _ = self.sb3.predict(inputs, deterministic=not explore)
        return np.asarray(actions, dtype=np.int64)

    def learn(
        self,
        env,
        episodes: int | None = None,
        steps: int | None = None,
        callbacks: Callback | list[Callback] | None = None,
        progress_bar: bool = False,
        reset_options: dict | None = None,
    ) -> SB3Learner:
        """Train on ``env``'s robot for ``episodes`` episodes or ``steps`` robot steps (give one),
        every episode from ``reset_options["init"]`` if given (else the env's ``init``). The
        algorithm's schedules span this run; its networks carry over between runs. Training
        stops early when a callback returns False."""
        with self.training(env, episodes, steps, callbacks, progress_bar, reset_options) as run:
            self.sb3.set_env(run.venv)
            self.sb3.set_random_seed(self.draw_seed())
            self.sb3.learn(run.transitions, callback=_CallbackBridge(run), reset_num_timesteps=True)
        return self


class SharedSB3Learner(SharedDeepLearner, SB3Learner):
    """An SB3 algorithm shared by every leg (:class:`~agents.deep.SharedDeepLearner`)."""


class CentralSB3Learner(CentralDeepLearner, SB3Learner):
    """An SB3 algorithm over the joint action (:class:`~agents.deep.CentralDeepLearner`)."""
