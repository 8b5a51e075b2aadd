"""Batched numpy environments: ``num_envs`` robots stepped at once, arrays in and out (DESIGN 5).

- :class:`HexapodVectorEnv`: the centralized view (:class:`HexapodCentralEnv`) as a Gymnasium
  ``VectorEnv``: joint actions ``[N]``, joint zones ``[N, n_legs]``.
- :class:`HexapodBatchEnv`: the per-leg multi-agent view for batched learners (PufferLib / JaxMARL
  style): leg actions ``[N, n_legs]``, each leg's observation index ``[N, n_legs]``.

Both are thin views of one :class:`RobotEpisodes`: a :class:`RobotBatch` of ``N`` robots with their
episodes (time limit, termination on fall) and next-step autoreset, all drawn from one generator.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, ClassVar

import numpy as np
from gymnasium.error import ResetNeeded
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from hexapod_envs import validation as check
from hexapod_envs.central import central_spaces, idle_outcome, reset_init, step_infos
from hexapod_envs.config import HexapodConfig
from hexapod_envs.model import HexapodModel
from hexapod_envs.simulator import RobotBatch, StepOutcome


class RobotEpisodes:
    """The episodes of ``num_envs`` robots on one :class:`RobotBatch`, with next-step autoreset.

    A step that ends a robot's episode (a fall with ``terminate_on_fall``, or ``max_episode_steps``
    steps) returns that episode's last observation with ``terminated`` / ``truncated`` set. The
    robot's next step ignores its action and resets it from the configured ``init``: it returns the
    new episode's first observation, reward 0, ``terminated = truncated = False`` and the infos of a
    reset. This is Gymnasium's ``AutoresetMode.NEXT_STEP``.

    Randomness comes from the generator passed in. Robots are stepped (failures and slip drawn for
    the whole batch) before the ending ones are reset (their ``init`` drawn), and a step in which
    every robot resets draws no failures, so a batch of one draws exactly what a single env that is
    reset by hand draws.
    """

    def __init__(
        self, options: dict[str, Any], num_envs: int, max_episode_steps: int | None
    ) -> None:
        self.num_envs = check.integer("num_envs", num_envs, 1)
        self.max_episode_steps = check.optional_integer("max_episode_steps", max_episode_steps, 1)
        self.config = HexapodConfig.from_options(options)
        self.model = HexapodModel(self.config)
        self.robots = RobotBatch(self.model, self.num_envs)
        self.autoreset = np.zeros(self.num_envs, dtype=bool)
        self.outcome: StepOutcome | None = None  # None until reset

    def reset(self, rng: np.random.Generator, options: dict[str, Any] | None) -> None:
        self.robots.reset(rng, reset_init(options))
        self.autoreset = np.zeros(self.num_envs, dtype=bool)
        self.outcome = idle_outcome(self.num_envs)

    def step(
        self,
        advance: Callable[[np.ndarray, np.random.Generator], StepOutcome],
        actions: np.ndarray,
        rng: np.random.Generator,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Step with ``advance(actions, rng)`` (``RobotBatch.step`` or ``step_joint``); returns
        ``rewards [N]``, ``terminations [N]`` and ``truncations [N]``."""
        if self.outcome is None:
            raise ResetNeeded("step: call reset() first")
        resetting = self.autoreset
        n_resetting = np.count_nonzero(resetting)
        if n_resetting == self.num_envs:
            outcome = idle_outcome(self.num_envs)
        else:
            outcome = advance(actions, rng)
        if n_resetting:
            self.robots.reset(rng, mask=resetting)
            outcome.reward[resetting] = 0.0
            outcome.clicks[resetting] = 0.0
            outcome.fallen[resetting] = False
        if self.config.terminate_on_fall:
            terminated = outcome.fallen.copy()
        else:
            terminated = np.zeros(self.num_envs, dtype=bool)
        if self.max_episode_steps is None:
            truncated = np.zeros(self.num_envs, dtype=bool)
        else:
            truncated = self.robots.steps >= self.max_episode_steps
        self.autoreset = terminated | truncated
        self.outcome = outcome
        return outcome.reward, terminated, truncated

    def infos(self) -> dict[str, np.ndarray]:
        return step_infos(self.robots, self.outcome)


class HexapodVectorEnv(VectorEnv):
    """``num_envs`` centralized hexapods (:class:`HexapodCentralEnv`) as a Gymnasium ``VectorEnv``.

    Actions are joint actions ``[num_envs]`` (``Discrete(M ** n_legs)`` each), observations the
    joint zones ``[num_envs, n_legs]``; rewards, terminations and truncations are ``[num_envs]``;
    ``infos`` maps ``odometer``, ``displacement`` and ``fallen`` to ``[num_envs]`` arrays (with
    Gymnasium's all-true ``_odometer``, ... masks). Episodes are truncated after
    ``max_episode_steps`` steps (None: never) and autoreset on the next step
    (``metadata["autoreset_mode"]`` is ``AutoresetMode.NEXT_STEP``; see :class:`RobotEpisodes`).

    ``reset(seed=s)`` seeds one generator for the whole batch (not ``s + i`` per robot), so that a
    batch of one is the central env seeded with ``s``. ``reset(options={"init": ...})`` sets every
    robot's start for this episode; autoresets start from the configured ``init``. The other keyword
    arguments are :class:`HexapodCentralEnv`'s (every :class:`HexapodConfig` option).
    """

    metadata: ClassVar[dict[str, Any]] = {
        "autoreset_mode": AutoresetMode.NEXT_STEP,
        "render_modes": [],
    }

    def __init__(
        self, num_envs: int = 1, max_episode_steps: int | None = None, **options: Any
    ) -> None:
        self._episodes = RobotEpisodes(options, num_envs, max_episode_steps)
        self.model = self._episodes.model
        self.config = self.model.config
        self.num_envs = self._episodes.num_envs
        self.max_episode_steps = self._episodes.max_episode_steps
        self.single_observation_space, self.single_action_space = central_spaces(self.model)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        super().reset(seed=seed)
        self._episodes.reset(self.np_random, options)
        return self._episodes.robots.zones, self._infos()

    def step(
        self, actions: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, np.ndarray]]:
        joint = check.index_array("actions", actions, (self.num_envs,), self.model.n_joint_actions)
        robots = self._episodes.robots
        rewards, terminated, truncated = self._episodes.step(
            robots.step_joint, joint, self.np_random
        )
        return robots.zones, rewards, terminated, truncated, self._infos()

    def _infos(self) -> dict[str, np.ndarray]:
        infos = self._episodes.infos()
        masks = {f"_{key}": np.ones(self.num_envs, dtype=bool) for key in infos}
        return {**infos, **masks}


class HexapodBatchEnv:
    """``num_envs`` hexapods whose legs are agents, stepped as arrays (for batched MARL learners).

    The per-leg view of :class:`HexapodParallelEnv`, laid out as arrays over robots and legs in
    agent order (``agents``: ``L1..Ln, R1..Rn``):

    - ``reset(seed=None, options=None) -> observations [N, n_legs]``
    - ``step(actions [N, n_legs]) -> (observations [N, n_legs], rewards [N], terminations [N],
      truncations [N], infos)``

    ``observations[i, j]`` is leg ``j``'s observation of robot ``i`` as one index in
    ``[0, obs_sizes[j])``: the zones the leg is coupled to, in egocentric order, in mixed radix with
    self most significant (``HexapodModel.observe_index``; the ``"index"`` obs_type of the parallel
    env). ``obs_sizes [n_legs]`` is ``n_zones ** K`` per leg and ``n_actions`` the basis behaviours
    per leg, the table sizes of tabular learners; ``roles`` and ``mirror_pairs`` say which legs may
    share a table. ``zones`` (``[N, n_legs]``) and ``state()`` (``[N]`` joint state indices) give
    the joint state. The reward ``[N]`` is shared by all legs of a robot. ``infos`` maps
    ``odometer``, ``displacement`` (clicks this step) and ``fallen`` to ``[N]`` arrays.

    Every array returned is fresh (safe to keep). Episodes end and autoreset exactly as in
    :class:`HexapodVectorEnv` (next step, ``AutoresetMode.NEXT_STEP``; see :class:`RobotEpisodes`),
    and ``reset(seed=s)`` seeds one generator for the batch. ``obs_type`` is accepted and unused
    (observations here are always indices); the other keyword arguments are every
    :class:`HexapodConfig` option.
    """

    autoreset_mode = AutoresetMode.NEXT_STEP

    def __init__(
        self, num_envs: int = 1, max_episode_steps: int | None = None, **options: Any
    ) -> None:
        self._episodes = RobotEpisodes(options, num_envs, max_episode_steps)
        self.model = model = self._episodes.model
        self.config = model.config
        self.num_envs = self._episodes.num_envs
        self.max_episode_steps = self._episodes.max_episode_steps
        morphology = model.morphology
        self.agents: tuple[str, ...] = morphology.names
        self.roles: dict[str, str] = dict(morphology.roles)
        self.mirror_pairs = morphology.mirror_pairs
        self.n_legs = model.n_legs
        self.n_zones = model.n_zones
        self.n_actions = model.n_actions
        self.obs_sizes = model.n_zones ** model.obs_sizes.astype(np.int64)
        self.np_random: np.random.Generator | None = None

    def reset(self, seed: int | None = None, options: dict[str, Any] | None = None) -> np.ndarray:
        if seed is not None or self.np_random is None:
            self.np_random, _ = seeding.np_random(seed)
        self._episodes.reset(self.np_random, options)
        return self._episodes.robots.observe_index()

    def step(
        self, actions: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, np.ndarray]]:
        actions = check.index_array(
            "actions", actions, (self.num_envs, self.n_legs), self.n_actions
        )
        robots = self._episodes.robots
        rewards, terminated, truncated = self._episodes.step(robots.step, actions, self.np_random)
        return robots.observe_index(), rewards, terminated, truncated, self._episodes.infos()

    @property
    def zones(self) -> np.ndarray:
        """``[N, n_legs]`` the joint zones of every robot, in agent order."""
        return self._episodes.robots.zones

    def state(self) -> np.ndarray:
        """``[N]`` every robot's joint state index (mixed radix, ``L1`` most significant)."""
        return self._episodes.robots.state.copy()
