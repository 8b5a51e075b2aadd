"""Stable-Baselines3 ``VecEnv`` views of a batch of hexapods, for the DQN baselines.

SB3 takes its own ``VecEnv``, not Gymnasium vector envs, and SuperSuit's PettingZoo converters
(``pettingzoo_env_to_vec_env_v1`` + ``concat_vec_envs_v1``) crash when SB3 seeds them, never set
``TimeLimit.truncated`` and share one info dict between the agents. These adapters step the robots
of one :class:`~hexapod_envs.vector.RobotEpisodes` (the episodes layer of the batched envs) and get
those three right:

- Seeding: SB3's ``seed(s)`` gives sub-env ``i`` the seed ``s + i``; all robots of a batch draw
  from one generator, seeded at the next ``reset()`` with ``s`` (sub-env 0's seed). So the base
  seeds of a sweep need no spacing, and a batch of one draws what ``HexapodBatchEnv`` seeded with
  ``s`` draws.
- Time limits: SB3's same-step autoreset. A sub-env whose episode ended returns the next episode's
  first observation; its info holds ``terminal_observation`` (the episode's last observation),
  and ``TimeLimit.truncated`` says the time limit ended it, not a termination (a fall with
  ``terminate_on_fall``). So SB3 bootstraps through time limits and never through terminations.
- Infos: a fresh dict per sub-env with ``odometer``, ``displacement``, ``fallen`` and
  ``TimeLimit.truncated``; at an episode's end also ``terminal_observation`` and ``episode``
  (``{"r": return, "l": length}``, the format of SB3's ``Monitor``, for its episode statistics).

Views of the same robots (the continuous face's per-leg view is
:class:`agents.sb3_continuous.ContinuousLegVecEnv`, a :class:`PerLegVecEnv` too):

- :class:`CentralVecEnv`: sub-env ``i`` is robot ``i``; the observation is its joint zones
  (``MultiDiscrete``), the action its joint action ``Discrete(M ** n_legs)``.
- :class:`LegVecEnv`: sub-env ``r * n_legs + j`` is leg ``j`` of robot ``r`` (parameter sharing);
  the observation is :class:`LegFeatures` of the leg (what it observes, one-hot, and which group it
  belongs to), the action the leg's ``Discrete(M)``, the reward its robot's shared reward. All legs
  of a robot end their episodes together.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from stable_baselines3.common.vec_env import VecEnv

from hexapod_envs import validation as check
from hexapod_envs.backend import KINEMATIC, Backend
from hexapod_envs.central import central_spaces, idle_outcome
from hexapod_envs.model import HexapodModel
from hexapod_envs.observations import PaddedViews, zones_onehot
from hexapod_envs.simulator import StepOutcome
from hexapod_envs.vector import RobotEpisodes


def leg_groups(
    model: HexapodModel, groups: Sequence[str] | None
) -> tuple[tuple[str, ...], np.ndarray]:
    """Return the distinct groups of ``groups`` (one per leg, agent order; None: the legs' roles) in
    first-seen order, and each leg's index among them ``[n_legs]``.

    Raises:
        ValueError: not one group per leg.
    """
    morphology = model.morphology
    if groups is None:
        groups = [morphology.roles[name] for name in morphology.names]
    if len(groups) != model.n_legs:
        raise ValueError(f"groups: expected one group per leg ({model.n_legs}), got {groups}")
    names = tuple(dict.fromkeys(groups))
    return names, np.array([names.index(g) for g in groups], dtype=np.int64)


class LegFeatures:
    """A leg's observation as a float vector: its observed zones one-hot, then its group one-hot.

    The observed zones are the leg's egocentric view (self first; ``HexapodModel.neighbours``),
    padded with all-zero blocks to the widest leg, so that every leg has the same input size. The
    group indicator (the leg's role by default) lets one shared network act differently for front,
    centre and rear legs while mirrored legs, which see the same thing, share a policy.

    Args:
        model: the hexapod model.
        groups: the group of each leg, in agent order (None: the legs' roles).
    """

    def __init__(self, model: HexapodModel, groups: Sequence[str] | None) -> None:
        self.group_names, self.leg_group = leg_groups(model, groups)
        self.n_zones = model.n_zones
        self.obs_sizes = model.obs_sizes.astype(np.int64)  # K per leg
        self.views = PaddedViews(model)
        self.k_max = self.views.width
        position = np.arange(self.k_max)
        self.valid = self.views.valid  # [L, K_max]
        # mixed radix of the index observation, self most significant (1 on padding)
        self.radix = np.where(
            self.valid, self.n_zones ** np.maximum(self.obs_sizes[:, None] - 1 - position, 0), 1
        )
        self.size = self.k_max * self.n_zones + len(self.group_names)
        self.space = spaces.Box(0.0, 1.0, shape=(self.size,), dtype=np.float32)

    def encode(self, seen: np.ndarray, legs: np.ndarray) -> np.ndarray:
        """Return ``[B, size]`` features of observed zones ``seen [B, K_max]`` (-1 on padding) of
        ``legs [B]``."""
        zones = zones_onehot(seen, self.n_zones)
        group = self.leg_group[legs][:, None] == np.arange(len(self.group_names))
        return np.concatenate([zones, group], axis=1).astype(np.float32)

    def of_zones(self, zones: np.ndarray) -> np.ndarray:
        """Return ``[N * L, size]``: every leg of every robot with joint zones ``[N, L]``,
        robot-major."""
        seen = self.views.seen(zones)  # [N, L, K_max]
        legs = np.tile(np.arange(zones.shape[1]), zones.shape[0])
        return self.encode(seen.reshape(-1, self.k_max), legs)

    def of_index(self, index: np.ndarray, legs: np.ndarray) -> np.ndarray:
        """Return ``[B, size]``: the features of index observations ``[B]`` (the ``"index"``
        obs_type, ``HexapodModel.observe_index``) of ``legs [B]``."""
        index, legs = np.asarray(index, dtype=np.int64), np.asarray(legs, dtype=np.int64)
        seen = np.where(self.valid[legs], (index[:, None] // self.radix[legs]) % self.n_zones, -1)
        return self.encode(seen, legs)


@dataclass(frozen=True)
class RobotStep:
    """The last step of every robot of a batch, in per-leg terms (what learners' callbacks see)."""

    zones: np.ndarray  # [N, L] before the step
    actions: np.ndarray  # [N, L] every leg's action; [N, L, 2] servo targets, continuous face
    rewards: np.ndarray  # [N]
    next_zones: np.ndarray  # [N, L] after the step (the last zones, if the episode ended)
    terminated: np.ndarray  # [N]
    truncated: np.ndarray  # [N]
    infos: dict[str, np.ndarray]  # odometer, displacement, fallen: [N] each
    returns: np.ndarray  # [N] the return of the episode so far (through this step)
    lengths: np.ndarray  # [N] steps of the episode so far

    @property
    def done(self) -> np.ndarray:
        return self.terminated | self.truncated


class HexapodVecEnv(VecEnv):
    """The SB3 ``VecEnv`` over ``n_robots`` robots; a subclass chooses the view (see the module).

    Args:
        n_robots: robots stepped at once.
        max_episode_steps: the time limit (``max_cycles`` of the PettingZoo env); None for none.
        options: the robots' options (every :class:`~hexapod_envs.config.HexapodConfig` option,
            and the backend's own).
        backend: whose robots (:mod:`hexapod_envs.backend`; the kinematic model by default, the
            MuJoCo body's ``PHYSICS``).
    """

    per_leg: bool = False
    """Whether each leg of a robot is a sub-env (else each robot is one)."""

    def __init__(
        self,
        n_robots: int,
        max_episode_steps: int | None,
        options: dict[str, Any],
        backend: Backend = KINEMATIC,
    ) -> None:
        self.episodes = RobotEpisodes(options, n_robots, max_episode_steps, backend)
        self.model = self.episodes.model
        self.n_robots = self.episodes.num_envs
        self.envs_per_robot = self.model.n_legs if self.per_leg else 1
        self.render_mode = None
        self.np_random: np.random.Generator | None = None
        self.last_step: RobotStep | None = None
        self._actions: np.ndarray | None = None
        self._returns = np.zeros(self.n_robots)
        self._robot_of_env = np.arange(self.n_robots * self.envs_per_robot) // self.envs_per_robot
        observation_space, action_space = self._spaces()
        super().__init__(self.n_robots * self.envs_per_robot, observation_space, action_space)

    # -- what a view defines ---------------------------------------------------------------------
    def _spaces(self) -> tuple[spaces.Space, spaces.Space]:
        raise NotImplementedError

    def _observe(self) -> np.ndarray:
        """The sub-envs' observations ``[num_envs, ...]`` of the robots as they are now."""
        raise NotImplementedError

    def _check_actions(self, actions: np.ndarray) -> np.ndarray:
        """The sub-envs' ``actions [num_envs]`` checked (a ValueError naming a bad one)."""
        return check.index_array("actions", actions, (self.num_envs,), int(self.action_space.n))

    def _step_robots(self, actions: np.ndarray) -> tuple[np.ndarray, tuple]:
        """The legs' actions ``[N, L]`` of the sub-envs' ``actions [num_envs]``, and the step
        (``RobotEpisodes.step``'s result) taken with them."""
        raise NotImplementedError

    # -- the VecEnv ------------------------------------------------------------------------------
    def reset(self) -> np.ndarray:
        seed = self._seeds[0]
        if seed is not None or self.np_random is None:
            self.np_random, _ = seeding.np_random(seed)
        options = self._options[0]
        if any(other != options for other in self._options):
            raise ValueError(
                "set_options: the robots of a batch reset together; give one options dict for all"
            )
        self.episodes.reset(self.np_random, options or None)
        self._returns[:] = 0.0
        self.last_step = None
        self._reset_seeds()
        self._reset_options()
        self.reset_infos = [{} for _ in range(self.num_envs)]
        return self._observe()

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = self._check_actions(actions)

    def step_wait(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[dict[str, Any]]]:
        if self._actions is None:
            raise RuntimeError("step_wait: call step_async(actions) first")
        robots = self.episodes.robots
        before = robots.zones
        leg_actions, (rewards, terminated, truncated) = self._step_robots(self._actions)
        self._actions = None
        self._returns += rewards
        step = RobotStep(
            before,
            leg_actions,
            rewards.copy(),
            robots.zones,
            terminated,
            truncated,
            self.episodes.infos(),
            self._returns.copy(),
            robots.steps.copy(),
        )
        self.last_step = step
        last_observations = self._observe()
        observations = last_observations
        if step.done.any():
            # A step in which no robot moves: RobotEpisodes resets the robots whose episode just
            # ended (its next-step autoreset) and leaves the others as they are.
            self.episodes.step(self._stand_still, None, self.np_random)
            self._returns[step.done] = 0.0
            observations = self._observe()
        per_env = self._robot_of_env
        return (
            observations,
            rewards[per_env].astype(np.float32),
            step.done[per_env],
            self._infos(step, last_observations),
        )

    def _stand_still(self, actions: None, rng: np.random.Generator) -> StepOutcome:
        return idle_outcome(self.n_robots)

    def _infos(self, step: RobotStep, last_observations: np.ndarray) -> list[dict[str, Any]]:
        per_env = self._robot_of_env
        timeout = (step.truncated & ~step.terminated)[per_env].tolist()
        infos = [
            {"odometer": o, "displacement": d, "fallen": f, "TimeLimit.truncated": t}
            for o, d, f, t in zip(
                step.infos["odometer"][per_env].tolist(),
                step.infos["displacement"][per_env].tolist(),
                step.infos["fallen"][per_env].tolist(),
                timeout,
                strict=True,
            )
        ]
        for env in np.flatnonzero(step.done[per_env]).tolist():
            robot = int(per_env[env])
            infos[env]["terminal_observation"] = last_observations[env].copy()
            infos[env]["episode"] = {
                "r": float(step.returns[robot]),
                "l": int(step.lengths[robot]),
            }
        return infos

    def close(self) -> None:
        pass

    def get_attr(self, attr_name: str, indices=None) -> list[Any]:
        """Return the batch's attribute, once per sub-env asked for (the sub-envs share it)."""
        return [getattr(self, attr_name)] * len(list(self._get_indices(indices)))

    def set_attr(self, attr_name: str, value: Any, indices=None) -> None:
        """Set the batch's attribute (shared by every sub-env)."""
        setattr(self, attr_name, value)

    def env_method(self, method_name: str, *method_args, indices=None, **method_kwargs):
        raise NotImplementedError(
            "env_method: the sub-envs of a robot batch are views of one batch, not env objects"
        )

    def env_is_wrapped(self, wrapper_class: type[gym.Wrapper], indices=None) -> list[bool]:
        return [False] * len(list(self._get_indices(indices)))


class CentralVecEnv(HexapodVecEnv):
    """Sub-env ``i`` is robot ``i`` seen by one central agent: joint zones in, joint action out
    (the spaces of :class:`~hexapod_envs.central.HexapodCentralEnv`)."""

    def _spaces(self) -> tuple[spaces.Space, spaces.Discrete]:
        return central_spaces(self.model)

    def _observe(self) -> np.ndarray:
        return self.episodes.robots.zones

    def _step_robots(self, actions: np.ndarray) -> tuple[np.ndarray, tuple]:
        robots = self.episodes.robots
        step = self.episodes.step(robots.step_joint, actions, self.np_random)
        return self.model.decode_action(actions), step


class PerLegVecEnv(HexapodVecEnv):
    """Sub-env ``r * n_legs + j`` is leg ``j`` of robot ``r``; a leg's observation ends with its
    group's indicator (:func:`leg_groups`). A subclass says what else it observes.

    Args:
        groups: the group of each leg for the indicator, in agent order; None for the legs'
            roles (``front``, ``centre``, ``rear``).
        (the others as :class:`HexapodVecEnv`)
    """

    per_leg = True

    def __init__(
        self,
        n_robots: int,
        max_episode_steps: int | None,
        options: dict[str, Any],
        groups: Sequence[str] | None = None,
        backend: Backend = KINEMATIC,
    ) -> None:
        self._groups = groups
        super().__init__(n_robots, max_episode_steps, options, backend)


class LegVecEnv(PerLegVecEnv):
    """Sub-env ``r * n_legs + j`` is leg ``j`` of robot ``r``, observing :class:`LegFeatures`
    (arguments as :class:`PerLegVecEnv`)."""

    def _spaces(self) -> tuple[spaces.Space, spaces.Discrete]:
        self.features = LegFeatures(self.model, self._groups)
        return self.features.space, spaces.Discrete(self.model.n_actions)

    def _observe(self) -> np.ndarray:
        return self.features.of_zones(self.episodes.robots.zones)

    def _step_robots(self, actions: np.ndarray) -> tuple[np.ndarray, tuple]:
        robots = self.episodes.robots
        legs = actions.reshape(self.n_robots, self.model.n_legs)
        return legs, self.episodes.step(robots.step, legs, self.np_random)
