"""The centralized single-agent Gymnasium view of the hexapod: one agent sees every leg's zone and
picks the joint action of all legs."""

from __future__ import annotations

import functools
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.error import ResetNeeded

from hexapod_envs import validation as check
from hexapod_envs.backend import KINEMATIC, Backend, Robots, reset_init
from hexapod_envs.model import HexapodModel
from hexapod_envs.rendering import EpisodeRenderer
from hexapod_envs.simulator import StepOutcome


def idle_outcome(n: int) -> StepOutcome:
    """Return the outcome of no step (after a reset): no reward, no distance, no fall."""
    return StepOutcome(reward=np.zeros(n), clicks=np.zeros(n), fallen=np.zeros(n, dtype=bool))


def central_spaces(model: HexapodModel) -> tuple[spaces.MultiDiscrete, spaces.Discrete]:
    """Return the centralized agent's spaces: the joint zones and the joint action."""
    zones = spaces.MultiDiscrete(np.full(model.n_legs, model.n_zones, dtype=np.int64))
    return zones, spaces.Discrete(model.n_joint_actions)


def step_infos(robots: Robots, outcome: StepOutcome) -> dict[str, np.ndarray]:
    """Per robot: ``odometer`` (clicks walked this episode), ``displacement`` (clicks walked this
    step, before any fall penalty) and ``fallen`` (this step fell). Fresh arrays: the last two are
    the outcome's own, which each step makes anew and which no env hands out anywhere else."""
    return {
        "odometer": robots.odometer.copy(),
        "displacement": outcome.clicks,
        "fallen": outcome.fallen,
    }


class HexapodCentralEnv(gym.Env):
    """
    A centralized controller walks the kinematic treadmill hexapod of Barfoot, Earon & D'Eleuterio
    ("A step in the right direction: learning hexapod gaits through reinforcement").

    ## Description
    The robot stands on a treadmill. Each of its ``2 * n_pairs`` legs (``L1..Ln``, ``R1..Rn``,
    numbered from the front) is in one zone of a cycle: for ``zones=3`` ``A`` (lifted), ``B`` (on
    the ground in front) and ``C`` (on the ground behind). At each step every leg applies a basis
    behaviour at once; legs on the ground through the step push the body forward, and the robot
    falls when the centre of mass is not strictly inside the support polygon of its stance feet.
    Here one agent controls every leg (the multi-agent view is ``HexapodParallelEnv``).

    ## Action Space
    ``Discrete(M ** n_legs)``: the joint action, in mixed radix with ``L1`` most significant
    (``HexapodModel.decode_action``), an integer (not a boolean). ``M = 2`` for ``basis="cyclic"``
    (0 stay, 1 advance to the next zone), ``M = n_zones`` for ``basis="goto"`` (action ``k`` moves
    the leg to zone ``k``), the basis's actions for a :class:`~hexapod_envs.basis.Basis`.

    ## Observation Space
    ``MultiDiscrete([n_zones] * n_legs)``: every leg's zone index in agent order ``L1..Ln, R1..Rn``
    (zone indices follow the cycle: for 4 zones ``A=0, B=1, D=2, C=3``).

    ## Rewards
    The treadmill odometer's advance in clicks (12 clicks for a full stroke of the whole support);
    a fall gives ``-fall_penalty * clicks_per_stroke`` instead.

    ## Episode End
    Termination: the robot falls and ``terminate_on_fall=True`` (off by default). Truncation: after
    ``max_episode_steps`` steps (the registered presets set it). ``step`` after a termination raises
    ``ResetNeeded``.

    ``reset(seed=..., options={"init": ...})`` starts from ``init`` for one episode (any other
    reset option is ignored with a warning naming it, once per env). ``info`` holds
    ``odometer`` (clicks walked this episode), ``displacement`` (clicks walked this step, before any
    fall penalty) and ``fallen``.

    ## Arguments
    Every :class:`HexapodConfig` option, validated when the env is made (see
    ``HexapodParallelEnv`` for each): ``n_pairs`` (3), ``zones`` (3, 4 or a ``Discretization``),
    ``basis`` (``"cyclic"``, ``"goto"`` or a ``Basis``), ``init`` (a zone string such as
    ``"BCBCBC"``, ``"random"`` or an array), ``p_fail`` (probability that a leg's zone change
    fails), ``faults`` (``{"L2": "stuck" | "lifted"}``), ``fall_penalty`` (strokes, 1.0),
    ``clicks_per_stroke`` (12), ``terminate_on_fall`` (False), ``slip_std`` (multiplicative
    Gaussian noise on the distance), ``odometer`` (``"continuous"`` or ``"integer"``). ``coupling``
    and ``obs_type`` shape the per-leg observations of the multi-agent views; they are accepted so
    that one set of options makes every API, and do not change the central agent's view.
    ``render_mode``: ``"ansi"`` (the gait diagram of the episode's latest 1024 steps), ``"human"``
    (the same, live in the terminal) or ``"rgb_array"`` (a top view). The robot is the class's
    ``backend``'s, as in ``HexapodParallelEnv``.

    ```python
    import gymnasium as gym
    import hexapod_envs

    env = gym.make("hexapod_envs/KafkaCentral-v0", p_fail=0.1)
    ```
    """

    metadata: ClassVar[dict[str, Any]] = {
        "render_modes": ["ansi", "human", "rgb_array"],
        "render_fps": 4,
    }
    backend: ClassVar[Backend] = KINEMATIC
    """Where the robot comes from (:mod:`hexapod_envs.backend`); the options go to it."""

    def __init__(self, render_mode: str | None = None, **options: Any) -> None:
        modes = self.metadata["render_modes"]
        self.render_mode = check.optional_choice("render_mode", render_mode, modes)
        self.robots = self.backend.robots(options, 1)
        self._warned_reset_keys: set[str] = set()
        """The robot this env steps (a batch of one of the backend's robots)."""
        self.model = self.robots.model
        self.config = self.model.config
        self.observation_space, self.action_space = central_spaces(self.model)
        self._outcome: StepOutcome | None = None  # None until reset
        self._done = False
        self._renderer = EpisodeRenderer(
            self.model, self.render_mode, functools.partial(self.backend.picture, self.robots)
        )

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        seed = check.seed("seed", seed)
        init = reset_init(options, self.model, warned=self._warned_reset_keys)
        super().reset(seed=seed)
        self.robots.reset(self.np_random, init)
        self._outcome, self._done = idle_outcome(1), False
        self._renderer.record(self.robots.zones[0], fallen=False, reset=True)
        return self._observe()

    def step(self, action: int) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        if self._outcome is None or self._done:
            raise ResetNeeded("step: call reset() to start an episode (after a termination too)")
        self._outcome = self._act(action)
        self._done = bool(self._outcome.fallen[0]) and self.config.terminate_on_fall
        self._renderer.record(self.robots.zones[0], bool(self._outcome.fallen[0]))
        if self.render_mode == "human":
            self.render()
        obs, info = self._observe()
        return obs, float(self._outcome.reward[0]), self._done, False, info

    def _act(self, action: Any) -> StepOutcome:
        """Check ``action`` (a joint action) and step the robot under it."""
        joint = check.index("action", action, self.model.n_joint_actions)
        return self.robots.step_joint(np.array([joint], dtype=np.int64), self.np_random)

    def _observation(self) -> np.ndarray:
        """Return the robot's observation as it stands: its joint zones."""
        return self.robots.zones[0]

    def _observe(self) -> tuple[np.ndarray, dict[str, Any]]:
        infos = step_infos(self.robots, self._outcome)
        return self._observation(), {key: value[0].item() for key, value in infos.items()}

    def render(self) -> str | np.ndarray | None:
        if self.render_mode is None:
            gym.logger.warn("render: the environment was made without a render_mode")
            return None
        if self._outcome is None:
            raise ResetNeeded("render: call reset() first")
        return self._renderer.render(
            self.robots.zones[0], float(self.robots.odometer[0]), bool(self._outcome.fallen[0])
        )

    def close(self) -> None:
        self._renderer.close()
