"""The PettingZoo environments: a native ``ParallelEnv`` over one robot, its AEC twin, and the
factories of the versioned preset modules."""

from __future__ import annotations

import functools
import warnings
from collections.abc import Collection, Mapping
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np
from gymnasium import spaces
from pettingzoo import AECEnv, ParallelEnv
from pettingzoo.utils import parallel_to_aec

from hexapod_envs import validation as check
from hexapod_envs.backend import KINEMATIC, Backend, Robots, reset_init
from hexapod_envs.observations import leg_observation_space, observe
from hexapod_envs.presets import PRESETS
from hexapod_envs.rendering import EpisodeRenderer

CACHED = 4096
"""At most this many joint states' observations, and as many action dicts' joint actions, are
kept by an env (the oldest go first): every state of the paper's robots, bounded memory beyond."""


def remember(cache: dict, key: Any, value: Any) -> Any:
    """Keep ``value`` under ``key`` in ``cache``, dropping the oldest entry past :data:`CACHED`;
    returns ``value``."""
    if len(cache) >= CACHED:
        del cache[next(iter(cache))]
    cache[key] = value
    return value


class LegAgentsEnv(ParallelEnv):
    """Give every PettingZoo face of the hexapod what it shares, whatever its legs do and see.

    That is: the agents' spaces by name, the episode's generator, the checks of a reset and a
    step, the end of a step (the shared reward, termination and truncation), and the episode's
    rendering. A subclass sets ``possible_agents``, ``agents``, ``model``, ``robots`` (a batch of
    one), ``max_cycles``, ``render_mode``, ``np_random`` (None), ``_observation_spaces`` and
    ``_action_spaces`` (agent -> space), ``_renderer`` (an :class:`EpisodeRenderer`),
    ``_started``, ``_fallen``, ``_steps`` (0 at a reset) and ``_warned_reset_keys`` (an empty set:
    the unknown reset keys warned about, :func:`reset_init`).
    """

    def observation_space(self, agent: str) -> spaces.Space:
        return self._observation_spaces[self._known(agent)]

    def action_space(self, agent: str) -> spaces.Space:
        return self._action_spaces[self._known(agent)]

    def _known(self, agent: str) -> str:
        if agent not in self._action_spaces:
            raise ValueError(f"unknown agent {agent!r}; the agents are {self.possible_agents}")
        return agent

    def _start(self, seed: Any, options: Any) -> Any:
        """Check a reset's ``seed`` and ``options``, then seed :attr:`np_random` (a fresh
        generator on the first reset without a seed); returns the reset's ``init``
        (:func:`reset_init`; an unknown key of ``options`` is a warning, once per key)."""
        seed = check.seed("seed", seed)
        init = reset_init(options, self.model, warned=self._warned_reset_keys)
        if seed is not None:
            self.np_random = np.random.default_rng(seed)
        elif self.np_random is None:
            self.np_random = np.random.default_rng()
        return init

    def _check_running(self) -> None:
        """Raise the RuntimeError of a step outside an episode."""
        if not self.agents:
            when = "the episode has ended" if self._started else "the environment was not reset"
            raise RuntimeError(f"step: {when}; call reset() first")

    def _end_step(
        self, observations: dict, infos: dict, reward: float, terminated: bool
    ) -> tuple[dict, dict, dict, dict, dict]:
        """Count the step and return its five dicts, every live agent sharing ``reward``; the
        episode ends (``agents`` empty) on ``terminated`` or after ``max_cycles`` steps."""
        self._steps += 1
        truncated = self._steps >= self.max_cycles
        rewards = dict.fromkeys(self.agents, reward)
        terminations = dict.fromkeys(self.agents, terminated)
        truncations = dict.fromkeys(self.agents, truncated)
        if terminated or truncated:
            self.agents = []
        if self.render_mode == "human":
            self.render()
        return observations, rewards, terminations, truncations, infos

    def render(self) -> str | np.ndarray | None:
        if self.render_mode is None:
            warnings.warn("render: the environment was made without a render_mode", stacklevel=2)
            return None
        if not self._started:
            raise RuntimeError("render: call reset() first")
        return self._renderer.render(
            self.robots.zones[0], float(self.robots.odometer[0]), self._fallen
        )

    def close(self) -> None:
        self._renderer.close()


class HexapodParallelEnv(LegAgentsEnv):
    """
    A kinematic hexapod walks on a treadmill; each leg is an agent, and all legs share one reward:
    how far the treadmill's odometer advanced.

    ## Description
    The robot has ``n_pairs`` leg pairs named ``L1..Ln`` (left) and ``R1..Rn`` (right), numbered
    from the front; agent order is ``L1..Ln, R1..Rn``. Each leg is in one zone of a cycle (3 zones
    ``A -> B -> C``: A lifted, B on the ground in front, C on the ground behind; 4 zones
    ``A -> B -> D -> C``: A lifted behind, B lifted in front, D on the ground in front, C on the
    ground behind). At every step all legs act at once. A leg on the ground both before and after
    the step is in stance, and its foot strokes relative to the body. The step is stable iff the
    centre of mass lies strictly inside the support polygon of the stance feet, at the start and at
    the end of the step; then the body moves by minus the mean stroke of the stance feet (feet that
    stay planted drag). Otherwise the robot falls and does not move.

    This is the model of Barfoot, Earon & D'Eleuterio, "A step in the right direction: learning
    hexapod gaits through reinforcement" (the ``Kafka`` and ``Cruse`` presets are its two settings).

    ## Action Space
    ``Discrete(M)`` per leg: the basis behaviours. ``basis="cyclic"`` (M = 2): 0 stays in the
    current zone, 1 moves to the next zone of the cycle. ``basis="goto"`` (M = zones): action ``k``
    moves straight to zone ``k``. A :class:`~hexapod_envs.basis.Basis` defines others. An action is
    a Python or numpy integer (booleans are not actions). A leg with a fault accepts its actions
    and ignores them.

    ## Observation Space
    Each leg observes the zones of the legs it is coupled to, in egocentric order (self,
    contralateral partner, ipsilateral others front to rear, contralateral others front to rear),
    so that mirrored legs see the same thing. ``obs_type="multidiscrete"``: ``MultiDiscrete`` of
    those zone indices; ``"index"``: ``Discrete(zones ** K)``, one mixed-radix index with self most
    significant; ``"onehot"``: float32 ``Box`` of the zones one-hot, concatenated; ``"padded"``:
    the one-hot padded to the widest leg's view, then the leg's role one-hot, so that every leg
    has the same space (for parameter-shared policies and SuperSuit). Observation
    arrays are read-only and shared by the visits of a joint state (copy one to change it), which
    spares a copy per agent and step. The joint zones
    (agent order) are ``state()`` in ``state_space`` (``MultiDiscrete``). ``roles`` maps each leg to
    ``"front"``, ``"centre"`` or ``"rear"``; ``mirror_pairs`` lists ``("L1", "R1"), ...``.

    ## Starting State
    ``init``: a zone string in agent order (``"BCBCBC"``), ``"random"`` (uniform over joint states)
    or an array of zone indices; ``reset(options={"init": ...})`` overrides it for one episode (any
    other reset option is ignored with a warning naming it, once per env).

    ## Rewards
    Every leg gets the same reward: the odometer's advance in clicks, ``clicks_per_stroke`` for one
    full stroke of the whole support; minus ``fall_penalty * clicks_per_stroke`` on a fall. With
    ``odometer="integer"`` the reward is the change of the integer odometer reading.

    ## Episode End
    - Termination: the robot falls and ``terminate_on_fall=True``.
    - Truncation: ``max_cycles`` steps.

    After either, ``agents`` is empty and ``step`` raises until ``reset``.

    ## Information
    Per leg, a fresh dict: ``odometer`` (clicks walked since reset, distance only), ``displacement``
    (clicks walked this step), ``fallen`` (this step fell) and ``zones`` (the joint zone string).

    ## Arguments
    - ``n_pairs=3``: leg pairs, 2 to 8.
    - ``zones=3``: 3, 4 or a :class:`~hexapod_envs.zones.Discretization`.
    - ``basis="cyclic"``: ``"cyclic"``, ``"goto"`` or a :class:`~hexapod_envs.basis.Basis` over
      the zones (see Action Space).
    - ``coupling="full"``: ``"full"`` (every leg sees every leg), ``"sparse"`` (self, the
      contralateral partner and the ipsilateral neighbours) or a bool adjacency matrix
      ``[n_legs, n_legs]`` with a true diagonal (``adj[i, j]``: leg i sees leg j).
    - ``obs_type="multidiscrete"``: ``"multidiscrete"``, ``"index"``, ``"onehot"`` or
      ``"padded"``.
    - ``init="random"``: see Starting State.
    - ``p_fail=0.0``: each action that would change a leg's zone fails (the leg stays) with this
      probability, independently.
    - ``faults={}``: leg name -> ``"stuck"`` (keeps its zone) or ``"lifted"`` (held in the first
      airborne zone).
    - ``fall_penalty=1.0``: strokes of reward lost on a fall, at most 1e6.
    - ``clicks_per_stroke=12.0``: odometer clicks per full stroke of the support, at most 1e6.
    - ``terminate_on_fall=False``: end the episode on a fall.
    - ``slip_std=0.0``: multiplicative Gaussian noise on the body displacement, at most 100 (the
      three bounds keep every reward finite).
    - ``odometer="continuous"``: ``"continuous"`` or ``"integer"`` (see Rewards).
    - ``max_cycles=100``: steps per episode.
    - ``render_mode=None``: ``"ansi"`` (the gait diagram of the episode's latest 1024 steps, as a
      string), ``"human"`` (the same, printed live to the terminal at every step, as wide as the
      terminal) or ``"rgb_array"`` (a top view).

    The robot is the class's ``backend``'s (:mod:`hexapod_envs.backend`): another body is this
    class with another backend, which may take options of its own and refuse some of these.
    """

    metadata: ClassVar[dict[str, Any]] = {
        "name": "hexapod_gait_v0",
        "render_modes": ["ansi", "human", "rgb_array"],
        "is_parallelizable": True,
        "render_fps": 4,
    }
    backend: ClassVar[Backend] = KINEMATIC
    """Where the robot comes from (:mod:`hexapod_envs.backend`); the options go to it."""

    def __init__(self, max_cycles: int = 100, render_mode: str | None = None, **options: Any):
        self.max_cycles = check.integer("max_cycles", max_cycles, 1)
        modes = self.metadata["render_modes"]
        self.render_mode = check.optional_choice("render_mode", render_mode, modes)
        self._options = dict(options)
        self._warned_reset_keys: set[str] = set()
        self.robots = self.make_robots(1)
        """The robot this env steps (a batch of one of the backend's robots)."""
        self.model = model = self.robots.model
        self.config = model.config

        morphology = model.morphology
        self.possible_agents = list(morphology.names)
        self.agents: list[str] = []
        self.roles = dict(morphology.roles)
        self.mirror_pairs = morphology.mirror_pairs
        self._observation_spaces = {
            name: leg_observation_space(model, i, self.config.obs_type)
            for i, name in enumerate(self.possible_agents)
        }
        self._action_spaces = {
            name: spaces.Discrete(model.n_actions) for name in self.possible_agents
        }
        self.state_space = spaces.MultiDiscrete(
            np.full(model.n_legs, model.n_zones, dtype=np.int64)
        )

        self.np_random: np.random.Generator | None = None
        self._action_radix = model.action_radix.tolist()
        self._agent_set = frozenset(self.possible_agents)  # the live agents: all, or none
        self._terminate_on_fall = bool(self.config.terminate_on_fall)
        self._steps = 0  # steps since reset
        self._state_views: dict[int, tuple[dict, str]] = {}
        self._joint_actions: dict[tuple[int, ...], int] = {}  # checked action tuples seen
        self._started = False
        self._fallen = False
        self._renderer = EpisodeRenderer(
            model, self.render_mode, functools.partial(self.backend.picture, self.robots)
        )

    @property
    def options(self) -> dict[str, Any]:
        """The keyword options the env was made with (its backend's, ``max_cycles`` and
        ``render_mode`` aside): with :attr:`backend`, what makes robots like its own."""
        return dict(self._options)

    def make_robots(self, n: int) -> Robots:
        """Return ``n`` robots like this env's own (its backend, its options): the robots of ``n``
        separate envs, to be stepped as one batch (each drawing from its own generator)."""
        return self.backend.robots(self._options, n)

    @property
    def variant(self) -> dict[str, Any]:
        """What the legs' observations and actions mean (``HexapodConfig.variant``): lookup-table
        controllers record it and load only into envs of the same variant."""
        return self.config.variant

    # -- episodes ----------------------------------------------------------------------------------
    def reset(
        self, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, Any], dict[str, dict[str, Any]]]:
        init = self._start(seed, options)
        self.robots.reset(self.np_random, init)
        self.agents = self.possible_agents[:]
        self._started = True
        self._fallen = False
        self._steps = 0
        if self.render_mode is not None:
            self._renderer.record(self.robots.zones[0], fallen=False, reset=True)
        if self.render_mode == "human":
            self.render()
        return self._observations_and_infos(0.0)

    def step(self, actions: dict[str, Any]) -> tuple[dict, dict, dict, dict, dict]:
        reward, clicks, self._fallen = self.robots.step_one(
            self._joint_action(actions), self.np_random
        )
        if self.render_mode is not None:
            self._renderer.record(self.robots.zones[0], self._fallen)
        terminated = self._fallen and self._terminate_on_fall
        return self._end_step(*self._observations_and_infos(clicks), reward, terminated)

    def state(self) -> np.ndarray:
        """Return the joint zones ``[n_legs]`` in agent order (an element of ``state_space``)."""
        return self.robots.zones[0].copy()

    def _joint_action(self, actions: Mapping[str, Any]) -> int:
        """The action dict as a joint action index; every mistake raises, naming agent and value.

        The joint actions of dicts of exact ``int`` actions are kept (:func:`remember`), so that
        a dict seen before is one lookup.
        """
        exact = type(actions) is dict and len(actions) == len(self.agents)
        if exact:
            values = tuple(map(actions.get, self.agents))
            exact = all(type(value) is int for value in values)  # 1.0 and True equal 1
            joint = self._joint_actions.get(values) if exact else None
            if joint is not None:
                return joint
        joint = self._checked_joint_action(actions)
        return remember(self._joint_actions, values, joint) if exact else joint

    def _checked_joint_action(self, actions: Mapping[str, Any]) -> int:
        self._check_running()
        if not isinstance(actions, Mapping):
            raise ValueError(f"actions: expected a dict agent -> action, got {actions!r}")
        if actions.keys() != self._agent_set:
            missing = [agent for agent in self.agents if agent not in actions]
            if missing:
                raise ValueError(f"actions: no action for agent(s) {missing}")
            extra = [agent for agent in actions if agent not in self._action_spaces]
            raise ValueError(f"actions: unknown agent(s) {extra}; the agents are {self.agents}")
        n_actions = self.model.n_actions
        return sum(
            check.index(f"actions[{agent!r}]", actions[agent], n_actions) * radix
            for agent, radix in zip(self.agents, self._action_radix, strict=True)
        )

    def _views(self, state: int) -> tuple[dict, str]:
        """Every agent's observation of joint state ``state`` (read-only arrays, or the index
        scalars) and its zone string, kept for the next visit (:func:`remember`)."""
        zones = self.model.decode_state(np.array([state]))
        seen = {}
        for i, name in enumerate(self.possible_agents):
            seen[name] = observation = observe(self.model, zones, i, self.config.obs_type)[0]
            if isinstance(observation, np.ndarray):
                observation.flags.writeable = False  # shared by every visit of the state
        return remember(
            self._state_views, state, (seen, self.model.discretization.format(zones[0]))
        )

    def _observations_and_infos(self, displacement: float) -> tuple[dict, dict]:
        """Fresh dicts of the observations and infos of the current joint state."""
        state = int(self.robots.state[0])
        observations, zones = self._state_views.get(state) or self._views(state)
        odometer = float(self.robots.odometer[0])
        info = {
            "odometer": odometer,
            "displacement": displacement,
            "fallen": self._fallen,
            "zones": zones,
        }
        return dict(observations), {name: info.copy() for name in self.possible_agents}


def parallel_env(**kwargs: Any) -> HexapodParallelEnv:
    """Make the PettingZoo parallel environment; ``kwargs`` as :class:`HexapodParallelEnv`'s."""
    return HexapodParallelEnv(**kwargs)


def env(**kwargs: Any) -> AECEnv:
    """Make the AEC twin of :func:`parallel_env` (through ``parallel_to_aec``, order enforcing)."""
    return parallel_to_aec(parallel_env(**kwargs))


def make_preset(
    preset: str,
    module: str,
    env_class: type[LegAgentsEnv] = HexapodParallelEnv,
    drop: Collection[str] = (),
    **kwargs: Any,
) -> LegAgentsEnv:
    """Make the env of ``preset`` for its versioned module ``module``.

    Args:
        preset: a name of :data:`~hexapod_envs.presets.PRESETS`, whose options and
            ``max_cycles`` are the defaults.
        module: the versioned module's ``__name__``; its last part is the env's
            ``metadata["name"]``.
        env_class: the env class (another backend's or face's makes its presets the same way).
        drop: the preset's options that ``env_class`` does not take, left out (the continuous
            face's presets drop :data:`~hexapod_envs.presets.DISCRETE_ONLY`).
        kwargs: keyword arguments of ``env_class``; they override the preset's (a preset's
            start follows ``n_pairs`` unless ``init`` is given).

    Returns:
        The ``env_class`` instance.
    """
    spec = PRESETS[preset]
    created = env_class(**{**spec.options(drop), "max_cycles": spec.max_cycles, **kwargs})
    created.metadata = {**created.metadata, "name": module.rsplit(".", 1)[-1]}
    return created


@dataclass(frozen=True)
class PresetEnv:
    """Make a preset's PettingZoo parallel env: what a versioned module calls ``parallel_env``.

    Calling it makes an ``env_class`` env by :func:`make_preset`: its keyword arguments (those of
    ``env_class``) override the preset's options and ``max_cycles``.

    Attributes:
        preset: a name of :data:`~hexapod_envs.presets.PRESETS`.
        module: the versioned module's ``__name__`` (its last part names the env).
        env_class: the env class of the face the module serves.
        drop: the preset's options that ``env_class`` does not take.
    """

    preset: str
    module: str
    env_class: type[LegAgentsEnv] = HexapodParallelEnv
    drop: Collection[str] = ()

    def __call__(self, **kwargs: Any) -> LegAgentsEnv:
        return make_preset(self.preset, self.module, self.env_class, self.drop, **kwargs)


@dataclass(frozen=True)
class PresetAECEnv:
    """Make the AEC twin of a preset's parallel env (through ``parallel_to_aec``): what a
    versioned module calls ``env``; keyword arguments as :class:`PresetEnv` takes them."""

    parallel_env: PresetEnv

    def __call__(self, **kwargs: Any) -> AECEnv:
        return parallel_to_aec(self.parallel_env(**kwargs))
