"""Batched environments: ``num_envs`` robots stepped at once, numpy arrays in and out, as
Gymnasium vector envs: :class:`HexapodVectorEnv` (the centralized view) and
:class:`HexapodBatchEnv` (the per-leg view, for batched multi-agent learners)."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any, ClassVar

import numpy as np
from gymnasium import spaces
from gymnasium.error import ResetNeeded
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from hexapod_envs import validation as check
from hexapod_envs.backend import KINEMATIC, Backend, reset_init
from hexapod_envs.central import central_spaces, idle_outcome, step_infos
from hexapod_envs.presets import PRESETS
from hexapod_envs.simulator import StepOutcome


class RobotEpisodes:
    """The episodes of ``num_envs`` robots of one backend, with next-step autoreset.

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
        self,
        options: Mapping[str, Any],
        num_envs: int,
        max_episode_steps: int | None,
        backend: Backend = KINEMATIC,
    ) -> None:
        self.num_envs = check.integer("num_envs", num_envs, 1)
        self.max_episode_steps = check.optional_integer("max_episode_steps", max_episode_steps, 1)
        self.robots = backend.robots(options, self.num_envs)
        self.model = self.robots.model
        self.config = self.model.config
        self.autoreset = np.zeros(self.num_envs, dtype=bool)
        self.outcome: StepOutcome | None = None  # None until reset

    def reset(self, rng: np.random.Generator, options: Mapping[str, Any] | None) -> None:
        """Reset every robot (``options``: ``reset(options=...)``'s, checked here)."""
        self.reset_to(rng, reset_init(options, self.model))

    def reset_to(self, rng: np.random.Generator, init: Any) -> None:
        """Reset every robot to ``init`` (what :func:`~hexapod_envs.backend.reset_init` gives)."""
        self.robots.reset(rng, init)
        self.autoreset = np.zeros(self.num_envs, dtype=bool)
        self.outcome = idle_outcome(self.num_envs)

    def step(
        self,
        advance: Callable[[np.ndarray, np.random.Generator], StepOutcome],
        actions: np.ndarray,
        rng: np.random.Generator,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Step with ``advance(actions, rng)`` (``Robots.step`` or ``step_joint``); returns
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


class RobotVectorEnv(VectorEnv):
    """A Gymnasium ``VectorEnv`` over the :class:`RobotEpisodes` of ``num_envs`` robots; the
    subclasses say what a robot observes and does.

    ``reset(seed=s)`` seeds one generator for the whole batch (not ``s + i`` per robot), so that a
    batch of one draws what the single env seeded with ``s`` draws. ``reset(options={"init": ...})``
    sets every robot's start for this episode; autoresets start from the configured ``init``.
    Episodes are truncated after ``max_episode_steps`` steps (None: never) and autoreset on the
    next step (``metadata["autoreset_mode"]`` is ``AutoresetMode.NEXT_STEP``; see
    :class:`RobotEpisodes`). Every array returned is fresh.
    """

    metadata: ClassVar[dict[str, Any]] = {
        "autoreset_mode": AutoresetMode.NEXT_STEP,
        "render_modes": [],
    }
    backend: ClassVar[Backend] = KINEMATIC
    """Where the robots come from (:mod:`hexapod_envs.backend`); the options go to it."""

    def __init__(
        self,
        num_envs: int = 1,
        max_episode_steps: int | None = None,
        render_mode: str | None = None,
        **options: Any,
    ) -> None:
        if render_mode is not None:  # gymnasium.make_vec passes the one given to it
            raise ValueError(
                f"render_mode: the vector envs render nothing (their render_modes are []); "
                f"expected None, got {render_mode!r}: render one robot with gymnasium.make"
            )
        self.render_mode = None
        self._episodes = RobotEpisodes(options, num_envs, max_episode_steps, self.backend)
        self.robots = self._episodes.robots
        self._warned_reset_keys: set[str] = set()
        """The ``num_envs`` robots this env steps (the backend's)."""
        self.model = self._episodes.model
        self.config = self.model.config
        self.num_envs = self._episodes.num_envs
        self.max_episode_steps = self._episodes.max_episode_steps
        self.single_observation_space, self.single_action_space = self._single_spaces()
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)

    @classmethod
    def from_preset(cls, preset: str, num_envs: int = 1, **overrides: Any) -> RobotVectorEnv:
        """Return ``num_envs`` robots of a preset (``"Kafka"``, ``"Cruse"``, ``"HexapodGait"``): its
        options, and its episode length as ``max_episode_steps``; ``overrides`` win."""
        if preset not in PRESETS:
            raise ValueError(f"preset: expected one of {sorted(PRESETS)}, got {preset!r}")
        spec = PRESETS[preset]
        return cls(num_envs, **{**spec.kwargs, "max_episode_steps": spec.max_cycles, **overrides})

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        seed = check.seed("seed", seed)
        init = reset_init(options, self.model, warned=self._warned_reset_keys)
        super().reset(seed=seed)
        self._episodes.reset_to(self.np_random, init)
        return self._observe(), self._infos()

    def step(
        self, actions: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, np.ndarray]]:
        shape, high = self._action_shape()
        actions = check.index_array("actions", actions, (self.num_envs, *shape), high)
        rewards, terminated, truncated = self._episodes.step(
            self._advance(), actions, self.np_random
        )
        return self._observe(), rewards, terminated, truncated, self._infos()

    # -- what a view defines ---------------------------------------------------------------------
    def _single_spaces(self) -> tuple[spaces.Space, spaces.Space]:
        """One robot's observation and action spaces."""
        raise NotImplementedError

    def _action_shape(self) -> tuple[tuple[int, ...], int]:
        """One robot's action shape, and the bound of each entry."""
        raise NotImplementedError

    def _advance(self) -> Callable[[np.ndarray, np.random.Generator], StepOutcome]:
        """The robots' step that takes the actions (``step`` or ``step_joint``)."""
        raise NotImplementedError

    def _observe(self) -> np.ndarray:
        raise NotImplementedError

    def _infos(self) -> dict[str, np.ndarray]:
        return self._episodes.infos()


class HexapodVectorEnv(RobotVectorEnv):
    """``num_envs`` centralized hexapods (:class:`~hexapod_envs.central.HexapodCentralEnv`) as a
    Gymnasium ``VectorEnv`` (see :class:`RobotVectorEnv` for seeding, episodes and autoreset).

    Actions are joint actions ``[num_envs]`` (``Discrete(M ** n_legs)`` each), observations the
    joint zones ``[num_envs, n_legs]``; rewards, terminations and truncations are ``[num_envs]``;
    ``infos`` maps ``odometer``, ``displacement`` and ``fallen`` to ``[num_envs]`` arrays (with
    Gymnasium's all-true ``_odometer``, ... masks). The keyword arguments are the central env's
    (every :class:`~hexapod_envs.config.HexapodConfig` option).
    """

    def _single_spaces(self) -> tuple[spaces.Space, spaces.Space]:
        return central_spaces(self.model)

    def _action_shape(self) -> tuple[tuple[int, ...], int]:
        return (), self.model.n_joint_actions

    def _advance(self) -> Callable[[np.ndarray, np.random.Generator], StepOutcome]:
        return self.robots.step_joint

    def _observe(self) -> np.ndarray:
        return self.robots.zones

    def _infos(self) -> dict[str, np.ndarray]:
        infos = self._episodes.infos()
        masks = {f"_{key}": np.ones(self.num_envs, dtype=bool) for key in infos}
        return {**infos, **masks}


class HexapodBatchEnv(RobotVectorEnv):
    """``num_envs`` hexapods whose legs are agents, stepped as arrays (for batched MARL learners),
    as a Gymnasium ``VectorEnv`` (see :class:`RobotVectorEnv` for seeding, episodes and autoreset).

    The per-leg view of :class:`~hexapod_envs.parallel.HexapodParallelEnv`, laid out as arrays over
    robots and legs in agent order (``agents``: ``L1..Ln, R1..Rn``):

    - ``reset(seed=None, options=None) -> (observations [N, n_legs], infos)``
    - ``step(actions [N, n_legs]) -> (observations [N, n_legs], rewards [N], terminations [N],
      truncations [N], infos)``

    ``observations[i, j]`` is leg ``j``'s observation of robot ``i`` as one index in
    ``[0, obs_sizes[j])``: the zones the leg is coupled to, in egocentric order, in mixed radix with
    self most significant (``HexapodModel.observe_index``; the ``"index"`` obs_type of the parallel
    env). One robot's spaces are ``single_observation_space = MultiDiscrete(obs_sizes)`` and
    ``single_action_space = MultiDiscrete([n_actions] * n_legs)``; ``observation_space`` and
    ``action_space`` are the batch's (``[N, n_legs]``). ``obs_sizes [n_legs]`` is ``n_zones ** K``
    per leg and ``n_actions`` the basis behaviours per leg, the table sizes of tabular learners;
    ``roles`` and ``mirror_pairs`` say which legs may share a table. ``zones`` (``[N, n_legs]``)
    and ``state()`` (``[N]`` joint state indices) give the joint state. The reward ``[N]`` is
    shared by all legs of a robot. ``infos`` maps ``odometer``, ``displacement`` (clicks this step)
    and ``fallen`` to ``[N]`` arrays, one entry per robot always (so no ``_key`` masks).

    ``obs_type`` is accepted and unused (observations here are always indices); the other keyword
    arguments are every :class:`~hexapod_envs.config.HexapodConfig` option.
    """

    autoreset_mode = AutoresetMode.NEXT_STEP
    """``metadata["autoreset_mode"]``."""

    def __init__(
        self, num_envs: int = 1, max_episode_steps: int | None = None, **options: Any
    ) -> None:
        super().__init__(num_envs, max_episode_steps, **options)
        model = self.model
        morphology = model.morphology
        self.agents: tuple[str, ...] = morphology.names
        self.roles: dict[str, str] = dict(morphology.roles)
        self.mirror_pairs = morphology.mirror_pairs
        self.n_legs = model.n_legs
        self.n_zones = model.n_zones
        self.n_actions = model.n_actions
        self.obs_sizes = self.single_observation_space.nvec.copy()

    def _single_spaces(self) -> tuple[spaces.Space, spaces.Space]:
        model = self.model
        observations = spaces.MultiDiscrete(model.n_zones ** model.obs_sizes.astype(np.int64))
        actions = spaces.MultiDiscrete(np.full(model.n_legs, model.n_actions, dtype=np.int64))
        return observations, actions

    def _action_shape(self) -> tuple[tuple[int, ...], int]:
        return (self.model.n_legs,), self.model.n_actions

    def _advance(self) -> Callable[[np.ndarray, np.random.Generator], StepOutcome]:
        return self.robots.step

    def _observe(self) -> np.ndarray:
        return self.robots.observe_index()

    @property
    def zones(self) -> np.ndarray:
        """``[N, n_legs]`` the joint zones of every robot, in agent order."""
        return self.robots.zones

    def state(self) -> np.ndarray:
        """Return ``[N]`` every robot's joint state index (mixed radix, ``L1`` most significant)."""
        return self.robots.state.copy()
