"""The per-leg Stable-Baselines3 ``VecEnv`` of the body's continuous face: one policy shared by
every leg, setting its servo targets.

:class:`ContinuousLegVecEnv` is :class:`~agents.sb3_adapter.LegVecEnv`'s view (sub-env ``r *
n_legs + j`` is leg ``j`` of robot ``r``, the reward its robot's shared reward, all legs of a
robot ending together) of the continuous face's robots
(:class:`~hexapod_envs.physics.continuous.ContinuousBody`); seeding, SB3's same-step autoreset
and the infos are :class:`~agents.sb3_adapter.HexapodVecEnv`'s.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from gymnasium import spaces

from agents.sb3_adapter import PerLegVecEnv, leg_groups
from hexapod_envs.physics.continuous import CONTINUOUS, ContinuousBody
from hexapod_envs.simulator import StepOutcome


class ContinuousLegVecEnv(PerLegVecEnv):
    """Sub-env ``r * n_legs + j`` is leg ``j`` of robot ``r`` of the body's continuous face.

    Observation (float32, unbounded): the leg's own observation on the continuous face (its
    angles and velocities, the torso's readings, its coupled legs' angles:
    :class:`~hexapod_envs.physics.continuous.PhysicsContinuousParallelEnv`'s layout), padded
    with zeros to the widest leg's, then its group one-hot, so that one shared network can act
    differently for front, centre and rear legs while mirrored legs, which see the same thing,
    share a policy. Action: ``Box(-1, 1, (2,))``, the leg's swing and lift servo targets (clipped
    to ``[-1, 1]``), held for ``control_period``. Reward: its robot's.

    Args:
        n_robots: robots stepped at once.
        max_episode_steps: the time limit in control periods; None for none.
        options: the robots' options (the continuous face's: the discrete faces' own are refused).
        control_period: seconds each action is held (None: the decision period; as on the
            continuous face).
        groups: the group of each leg for the indicator, in agent order; None for the legs'
            roles (``front``, ``centre``, ``rear``).

    Raises:
        ValueError: a bad option, control period or groups.
    """

    def __init__(
        self,
        n_robots: int,
        max_episode_steps: int | None,
        options: dict[str, Any],
        control_period: float | None = None,
        groups: Sequence[str] | None = None,
    ) -> None:
        self._control_period = control_period
        super().__init__(n_robots, max_episode_steps, options, groups, CONTINUOUS)

    def _spaces(self) -> tuple[spaces.Box, spaces.Box]:
        self.body = ContinuousBody(self.episodes.robots, self._control_period)
        names, group = leg_groups(self.model, self._groups)
        self.group_names = names
        self.indicator = (group[:, None] == np.arange(len(names))).astype(np.float32)
        size = self.body.width + len(names)
        observation_space = spaces.Box(-np.inf, np.inf, shape=(size,), dtype=np.float32)
        return observation_space, spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)

    def _observe(self) -> np.ndarray:
        legs = self.body.leg_observations()  # [N, L, width]
        indicator = np.broadcast_to(self.indicator, (len(legs), *self.indicator.shape))
        return np.concatenate([legs, indicator], axis=2).reshape(self.num_envs, -1)

    def _check_actions(self, actions: np.ndarray) -> np.ndarray:
        """The sub-envs' ``actions [num_envs, 2]`` as float64 (a ValueError unless finite)."""
        try:
            values = np.asarray(actions, dtype=np.float64)
        except (TypeError, ValueError):
            values = np.full(0, np.nan)
        if values.shape != (self.num_envs, 2) or not np.isfinite(values).all():
            raise ValueError(
                f"actions: expected [{self.num_envs}, 2] finite numbers in [-1, 1] (each leg's "
                f"swing and lift), got {actions!r:.200}"
            )
        return values

    def _step_robots(self, actions: np.ndarray) -> tuple[np.ndarray, tuple]:
        legs = actions.reshape(self.n_robots, self.model.n_legs, 2)
        return legs, self.episodes.step(self._hold, legs, self.np_random)

    def _hold(self, actions: np.ndarray, rng: np.random.Generator) -> StepOutcome:
        """Hold the legs' servo targets ``actions [N, L, 2]`` for a control period (no draws)."""
        return self.body.step(actions)
