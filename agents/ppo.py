"""Stable-Baselines3 PPO on the hexapod, shared per leg or central (:mod:`agents.sb3_learner`).

- :class:`SharedPPO` (``shared_ppo``): one PPO shared by every leg, over
  :class:`~agents.sb3_adapter.LegVecEnv` (``share="roles"`` by default).
- :class:`CentralPPO` (``central_ppo``): one PPO over the joint zones and the joint action.

Their defaults fit the presets' short episodes (``gamma`` 0.9, short rollouts); every PPO argument
is a hyperparameter, with ``n_envs``, ``net_arch`` and ``torch_threads``.
"""

from __future__ import annotations

from typing import Any, ClassVar

from stable_baselines3 import PPO

from agents.sb3_learner import CentralSB3Learner, SharedSB3Learner

PPO_DEFAULTS: dict[str, Any] = {
    "learning_rate": 1e-3,
    "n_steps": 16,
    "batch_size": 128,
    "n_epochs": 4,
    "gamma": 0.9,
    "ent_coef": 0.01,
}
"""The PPO arguments both learners start from (SB3's defaults otherwise)."""


class SharedPPO(SharedSB3Learner):
    """One PPO shared by every leg; each leg acts on its observation and its group."""

    name = "shared_ppo"
    algorithm = PPO
    defaults: ClassVar[dict[str, Any]] = PPO_DEFAULTS
    saved_networks = 2  # the policy's and the value function's MLPs


class CentralPPO(CentralSB3Learner):
    """One PPO over the joint zones, picking the joint action."""

    name = "central_ppo"
    algorithm = PPO
    saved_networks = 2  # the policy's and the value function's MLPs
    defaults: ClassVar[dict[str, Any]] = {**PPO_DEFAULTS, "batch_size": 64, "n_steps": 64}
