"""The base of the deep learners: what a learner with networks shares, whatever trains them.

:class:`DeepLearner` owns the learners' surface (``agents.registry``) around a network: the
table layout and seeding, one torch thread per worker, the batched robots a ``learn`` steps
(:class:`~agents.sb3_adapter.LegVecEnv` or :class:`~agents.sb3_adapter.CentralVecEnv`), the
bridge that shows every robot step to the callbacks (curves, progress bar), ``act``, the greedy
lookup table read back by enumerating the observations, and ``save`` / ``load``. Two views:

- :class:`SharedDeepLearner`: one network shared by every leg (parameter sharing), fed
  :class:`~agents.sb3_adapter.LegFeatures` (the leg's observation one-hot and its table group;
  ``share="roles"`` by default) and picking the leg's ``Discrete(M)`` action; its greedy table
  per group enumerates the group's observation indices.
- :class:`CentralDeepLearner`: one network over the joint zones and the joint action (``share``
  None); its greedy table enumerates the joint states, a per-leg table only when every leg
  observes every leg.

Stable-Baselines3 algorithms are learners through :mod:`agents.sb3_learner`. A plain-torch learner
subclasses :class:`TorchLearner` and writes ``policy`` and ``learn``::

    class NeuralQ(TorchLearner):  # tests/agents/test_deep_learners.py has it in full
        name = "neural_q"

        def policy(self, inputs):                 # [B, features] -> [B, n_actions] scores
            return self.network(inputs)

        def learn(self, env, episodes=None, steps=None, callbacks=None, progress_bar=False,
                  reset_options=None):
            with self.training(env, episodes, steps, callbacks, progress_bar,
                               reset_options) as run:
                observations = run.reset()
                while run.running:
                    actions = ...                 # from self.policy(torch.as_tensor(observations))
                    observations, rewards, dones = run.step(actions)
                    ...                           # update self.network
            return self

``env`` is always the hexapod's PettingZoo env (``pettingzoo.make("parallel",
"hexapod_envs/Kafka-v0")``, kinematic or physics); ``learn`` reads its configuration and
``max_cycles`` and steps ``n_envs`` copies of its robot in the batched model.

Counting. ``steps`` / ``num_timesteps`` count robot steps; a budget is rounded up to whole steps
of the batch. Callbacks (:mod:`agents.callbacks`) see every robot step as a PettingZoo transition,
robot by robot within a batch step (so with ``n_envs > 1`` the robots' streams interleave).

Seeds. The learner's generator (seeded by ``seed``) draws the seed of the networks at
construction and of the robots at every ``learn``. So a run is determined by ``seed``.

Files. Loading never unpickles: a saved learner is one ``torch.save`` file of the network's state
dict and a JSON string of metadata, read with ``torch.load(weights_only=True, mmap=True)`` within
the bounds of :mod:`agents.torch_files` (a stored zip of at most 1 GiB, networks no larger than
the file could hold, each tensor checked against the network before it is copied).
"""

from __future__ import annotations

import io
import itertools
import json
import pickle
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any, ClassVar, TypeVar

import numpy as np
import torch
from gymnasium import spaces

from agents.callbacks import Callback, CallbackList
from agents.controller import LookupTableController
from agents.episodes import Episode, Transition
from agents.layout import TableLayout, check_env_matches
from agents.sb3_adapter import CentralVecEnv, HexapodVecEnv, LegFeatures, LegVecEnv, RobotStep
from agents.torch_files import MAX_FILE_BYTES, check_archive, check_declared_size, check_weights
from agents.training import Budget, callback_of
from hexapod_envs import validation as check
from hexapod_envs.central import central_spaces
from hexapod_envs.files import naming_the_file, parse_json, regular_file, write_atomically
from hexapod_envs.observations import observe
from hexapod_envs.parallel import HexapodParallelEnv

FORMAT_VERSION = 1
MAX_GREEDY_STATES = 1 << 20
"""A central learner's greedy table enumerates the joint states only up to this many."""


@contextmanager
def torch_threads(n: int) -> Iterator[None]:
    """Run with ``n`` torch threads, then restore the previous number."""
    before = torch.get_num_threads()
    torch.set_num_threads(n)
    try:
        yield
    finally:
        torch.set_num_threads(before)


def hexapod_parallel_env(env: Any) -> HexapodParallelEnv:
    """Return ``env`` as the hexapod's PettingZoo env, else a ValueError."""
    base = getattr(env, "unwrapped", env)
    if not isinstance(base, HexapodParallelEnv):
        raise ValueError(
            "env: the deep learners step the hexapod's batched model and need its PettingZoo env "
            "(hexapod_envs.parallel_env(...) or pettingzoo.make('parallel', "
            f"'hexapod_envs/Kafka-v0')), got {env!r}"
        )
    return base


def net_arch(value: Any) -> tuple[int, ...]:
    """Return ``value`` as the hidden layer widths of an MLP: a sequence of positive integers."""
    if not isinstance(value, (tuple, list)) or not all(
        check.is_integer(w) and w >= 1 for w in value
    ):
        raise ValueError(f"net_arch: expected a sequence of positive integers, got {value!r}")
    return tuple(int(w) for w in value)


Hyperparameters = TypeVar("Hyperparameters")


def hyperparameters_of(cls: type[Hyperparameters], kwargs: Mapping[str, Any]) -> Hyperparameters:
    """Return the dataclass of hyperparameters ``cls`` made of ``kwargs``.

    Raises:
        ValueError: an unknown name (naming every field of ``cls``), or a bad value (its own
            checks').
    """
    names = [f.name for f in fields(cls)]
    unknown = sorted(set(kwargs) - set(names))
    if unknown:
        raise ValueError(f"unknown hyperparameter(s) {unknown}; the hyperparameters are {names}")
    return cls(**kwargs)


@dataclass(frozen=True)
class DeepHyperparameters:
    """The settings every deep learner takes, validated on construction."""

    n_envs: int = 8
    """Robots stepped at once (a shared learner has ``n_envs * n_legs`` sub-envs)."""
    net_arch: tuple[int, ...] = (64, 64)
    """Hidden layer widths of the networks (MLPs)."""
    torch_threads: int = 1
    """Torch threads while building, training and acting (small networks are fastest on one:
    a 2-thread pool makes a single forward pass ~30 times slower on 2 cores)."""

    def __post_init__(self) -> None:
        check.integer("n_envs", self.n_envs, 1)
        check.integer("torch_threads", self.torch_threads, 1)
        object.__setattr__(self, "net_arch", net_arch(self.net_arch))

    def to_dict(self) -> dict[str, Any]:
        """Return every hyperparameter by name (what :func:`hyperparameters_of` takes back)."""
        return {
            "n_envs": self.n_envs,
            "net_arch": list(self.net_arch),
            "torch_threads": self.torch_threads,
        }


class Training:
    """One ``learn`` run's robots and budget (:meth:`DeepLearner.training`): step them with
    :meth:`step` while :attr:`running`; every step is counted and shown to the callbacks."""

    def __init__(
        self,
        learner: DeepLearner,
        env: HexapodParallelEnv,
        budget: Budget,
        callback: CallbackList,
        venv: HexapodVecEnv,
    ) -> None:
        self.learner, self.env, self.budget, self.callback, self.venv = (
            learner,
            env,
            budget,
            callback,
            venv,
        )
        self.transitions = self.robot_steps * venv.envs_per_robot
        """The budget's robot steps in sub-env transitions (SB3's ``total_timesteps``)."""
        self.running = True

    @property
    def robot_steps(self) -> int:
        """The robot steps of the budget (an episode budget: its episodes' steps)."""
        total = self.budget.total
        return total * (1 if self.budget.unit == "steps" else self.env.max_cycles)

    def reset(self) -> np.ndarray:
        """Return the sub-envs' first observations (the robots seeded from the learner's
        generator)."""
        self.venv.seed(self.learner.draw_seed())
        return self.venv.reset()

    def step(self, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Step every sub-env with ``actions [num_envs]``: ``(observations, rewards, dones)`` as
        SB3's ``VecEnv`` (same-step autoreset); sets :attr:`running`."""
        observations, rewards, dones, _ = self.venv.step(actions)
        self.after_step()
        return observations, rewards, dones

    def after_step(self) -> bool:
        """Count the batch's last step and tell the callbacks; False (and :attr:`running`) once
        a callback stops or the budget is spent."""
        self.running = self.learner.after_batch_step(self.venv.last_step, self.callback, self.env)
        if self.budget.unit == "steps":
            self.running = self.running and self.learner.budget.elapsed < self.robot_steps
        return self.running


class DeepLearner:
    """A learner with networks (see the module docstring); the views subclass it.

    Args:
        env: the hexapod's PettingZoo env (only its agents, spaces and configuration are read).
        share: how agents share tables (:meth:`agents.layout.TableLayout.from_env`), as the view
            takes it.
        seed: seeds the learner's generator (see the module docstring).
        hyperparameters: ``n_envs``, ``net_arch``, ``torch_threads`` (and a subclass's own).

    Raises:
        ValueError: an env that is not the hexapod's, a bad ``share`` or ``seed``, an unknown
            or bad hyperparameter.
    """

    name: ClassVar[str]
    vec_env_class: ClassVar[type[HexapodVecEnv]]
    file_format: ClassVar[str] = "hexapod-gaits/deep"
    file_description: ClassVar[str] = "a deep learner file"
    saved_networks: ClassVar[int] = 1
    """The MLPs of ``net_arch`` its file holds (at least), for the size bound of ``load``."""

    def __init__(
        self,
        env,
        *,
        share: str | Mapping[str, str] | None = None,
        seed: int | None = None,
        **hyperparameters: Any,
    ) -> None:
        env = hexapod_parallel_env(env)
        self.hyperparameters = self._hyperparameters(hyperparameters)
        self.seed = check.seed("seed", seed)
        self.rng = np.random.default_rng(self.seed)
        self.layout = TableLayout.from_env(env, self._check_share(share))
        self.model = env.model
        self.num_timesteps = 0
        self.num_episodes = 0
        self.budget = Budget("steps", 1)
        with torch_threads(self.hyperparameters.torch_threads):
            self._build(self._vec_env(env, None), self.draw_seed())

    # -- what a subclass writes ------------------------------------------------------------------
    @classmethod
    def _hyperparameters(cls, kwargs: Mapping[str, Any]):
        """The learner's settings of ``kwargs`` (a ValueError naming a bad or unknown one)."""
        return hyperparameters_of(DeepHyperparameters, kwargs)

    def _build(self, venv: HexapodVecEnv, seed: int) -> None:
        """Build the networks for ``venv``'s spaces, seeded with ``seed``."""
        raise NotImplementedError

    def _network(self) -> torch.nn.Module:
        """The module whose state dict is the saved learner."""
        raise NotImplementedError

    def _policy_actions(self, inputs: np.ndarray, explore: bool) -> np.ndarray:
        """The actions ``[B]`` for a batch of network inputs: exploring or greedy."""
        raise NotImplementedError

    def _check_share(self, share):
        return share

    def _vec_env_kwargs(self) -> dict[str, Any]:
        return {}

    def _inputs(self, observations: Mapping) -> tuple[list[str], np.ndarray]:
        """The agents observed and the network inputs to compute their actions from."""
        raise NotImplementedError

    def _to_agents(self, agents: list[str], actions: np.ndarray) -> dict:
        """The network's actions as a dict of every observed agent's action."""
        raise NotImplementedError

    def greedy_controller(self) -> LookupTableController:
        raise NotImplementedError

    # -- acting ----------------------------------------------------------------------------------
    def act(self, observations: Mapping, explore: bool = True) -> dict:
        """Exploring or greedy actions for the agents in ``observations`` (the env's)."""
        agents, inputs = self._inputs(observations)
        with torch_threads(self.hyperparameters.torch_threads):
            actions = self._policy_actions(inputs, explore)
        return self._to_agents(agents, actions)

    def _agent_indices(self, observations: Mapping) -> tuple[list[str], np.ndarray]:
        """The observed agents in agent order and their flat observation indices (the ``index``
        observation, self most significant); a ValueError for an unknown agent or a value
        outside its space."""
        agents, _ = self.layout.agents_in(observations, "observations")
        return agents, self.layout.flat(agents, observations, "observations", "observations")

    def greedy_actions(self, inputs: np.ndarray) -> np.ndarray:
        """Return the greedy actions ``[B]`` of a batch of network inputs."""
        with torch_threads(self.hyperparameters.torch_threads):
            return self._policy_actions(inputs, explore=False)

    # -- learning --------------------------------------------------------------------------------
    def draw_seed(self) -> int:
        """Return a seed drawn from the learner's generator."""
        return int(self.rng.integers(0, 2**31 - 1))

    def _vec_env(self, env: HexapodParallelEnv, reset_options: dict | None) -> HexapodVecEnv:
        options = env.options
        options.update(check.keys("reset_options", reset_options, ("init",)))
        return self.vec_env_class(
            self.hyperparameters.n_envs,
            env.max_cycles,
            options,
            backend=env.backend,
            **self._vec_env_kwargs(),
        )

    @contextmanager
    def training(
        self,
        env,
        episodes: int | None,
        steps: int | None,
        callbacks: Callback | list[Callback] | None,
        progress_bar: bool,
        reset_options: dict | None,
    ) -> Iterator[Training]:
        """Yield one ``learn`` run on ``env``'s robot for ``episodes`` episodes or ``steps`` robot
        steps (give one), every episode from ``reset_options["init"]`` if given: the callbacks are
        started and ended around it, torch runs on ``torch_threads`` threads within it.

        Raises:
            ValueError: an env whose agents or spaces are not the learner's, a bad budget or
                reset option.
        """
        env = hexapod_parallel_env(env)
        check_env_matches(self.layout, env)
        budget = Budget.of(episodes, steps)
        callback = callback_of(callbacks, progress_bar)
        venv = self._vec_env(env, reset_options)
        self.budget = budget
        callback.init_callback(self)
        callback.on_training_start()
        with torch_threads(self.hyperparameters.torch_threads):
            yield Training(self, env, budget, callback, venv)
        callback.on_training_end()

    def after_batch_step(
        self, step: RobotStep, callback: CallbackList, env: HexapodParallelEnv
    ) -> bool:
        """Count a batch step of SB3's and tell the callbacks; False stops training."""
        done = step.done
        if not callback.callbacks:
            self._count(steps=len(done), episodes=int(done.sum()))
            running = True
        else:
            running = self._notify(step, callback, env)
        return running and (self.budget.unit == "steps" or self.budget.elapsed < self.budget.total)

    def _count(self, steps: int, episodes: int) -> None:
        self.num_timesteps += steps
        self.num_episodes += episodes
        elapsed = self.budget.elapsed + (steps if self.budget.unit == "steps" else episodes)
        self.budget = Budget(self.budget.unit, self.budget.total, elapsed)

    def _notify(self, step: RobotStep, callback: CallbackList, env: HexapodParallelEnv) -> bool:
        """Each robot's step as a PettingZoo transition, robot by robot (callbacks only)."""
        agents = self.layout.agents
        obs_type = env.config.obs_type

        def per_robot(zones: np.ndarray) -> list[dict]:
            legs = [observe(self.model, zones, j, obs_type) for j in range(len(agents))]
            return [{a: legs[j][r] for j, a in enumerate(agents)} for r in range(len(zones))]

        observations, next_observations = per_robot(step.zones), per_robot(step.next_zones)
        zones = [self.model.discretization.format(z) for z in step.next_zones]
        running = True
        for r in range(len(step.rewards)):
            info = {key: value[r].item() for key, value in step.infos.items()}
            infos = {a: {**info, "zones": zones[r]} for a in agents}
            transition = Transition(
                observations[r],
                {a: int(x) for a, x in zip(agents, step.actions[r], strict=True)},
                dict.fromkeys(agents, float(step.rewards[r])),
                next_observations[r],
                dict.fromkeys(agents, bool(step.terminated[r])),
                dict.fromkeys(agents, bool(step.truncated[r])),
            )
            running = callback.on_step(transition, infos) and running
            self._count(steps=1, episodes=0)
            if step.done[r]:
                returns = dict.fromkeys(agents, float(step.returns[r]))
                episode = Episode(returns, int(step.lengths[r]), infos, finished=True)
                running = callback.on_episode_end(episode) and running
                self._count(steps=0, episodes=1)
        return running

    # -- save / load -----------------------------------------------------------------------------
    def _metadata(self) -> dict[str, Any]:
        return {
            "format": self.file_format,
            "version": FORMAT_VERSION,
            "learner": self.name,
            "hyperparameters": self.hyperparameters.to_dict(),
            "share": self._saved_share(),
            "seed": self.seed,
            "agents": list(self.layout.agents),
            "observation_space": repr(self.spaces[0]),
            "action_space": repr(self.spaces[1]),
            "num_timesteps": self.num_timesteps,
            "num_episodes": self.num_episodes,
            "budget": self.budget.to_saved(),
            "rng": self.rng.bit_generator.state,
        }

    def _restore(self, meta: dict) -> None:
        """Take back the counters (and anything else a subclass saved) from ``meta``."""
        self.num_timesteps = check.integer("num_timesteps", meta["num_timesteps"], 0)
        self.num_episodes = check.integer("num_episodes", meta["num_episodes"], 0)
        self.budget = Budget.from_saved(meta["budget"])
        check.restore_state(self.rng, meta["rng"])

    def _saved_share(self):
        return dict(self.layout.groups)

    def save(self, path: str | Path) -> None:
        """Write the policy's networks and the metadata with ``torch.save`` (atomically; no
        pickled objects, see the module docstring)."""
        buffer = io.BytesIO()
        policy = {key: value.cpu() for key, value in self._network().state_dict().items()}
        torch.save({"metadata": json.dumps(self._metadata()), "policy": policy}, buffer)
        write_atomically(path, lambda file: file.write(buffer.getvalue()))

    @classmethod
    def load(cls, path: str | Path, env) -> DeepLearner:
        """Read a learner written by :meth:`save`, for ``env`` (whose spaces it must fit), within
        the bounds of :mod:`agents.torch_files`.

        Called on a base class, the class is the registered learner the file names.

        Raises:
            FileNotFoundError: no such file.
            ValueError: not such a file (naming it and what is wrong), too large a file, or one
                saved for other agents or spaces.
        """
        what = cls.file_description
        path = regular_file(path, what, MAX_FILE_BYTES)
        check_archive(path, what)
        try:
            data = torch.load(path, map_location="cpu", weights_only=True, mmap=True)
        except (RuntimeError, pickle.UnpicklingError, EOFError, OSError, ValueError) as error:
            why = str(error) or type(error).__name__
            raise ValueError(f"{path}: not {what} ({why})") from None
        if not isinstance(data, dict) or not isinstance(data.get("metadata"), str):
            raise ValueError(f"{path}: not {what} (no metadata)")
        try:
            meta = parse_json(data["metadata"])
        except ValueError as error:
            raise ValueError(f"{path}: not {what} (metadata: {error})") from None
        named = meta.get("learner") if isinstance(meta, dict) else None
        kind = cls if hasattr(cls, "name") else cls._registered(named) or cls
        check.file_format(path, meta, kind.file_format, FORMAT_VERSION, what)
        with naming_the_file(path):
            hyperparameters = check.mapping("hyperparameters", meta["hyperparameters"])
            arch = kind._hyperparameters(hyperparameters).net_arch
            check_declared_size(arch, kind.saved_networks, path.stat().st_size)
            return kind._from_saved(meta, data, env)

    @classmethod
    def _from_saved(cls, meta: dict, data: dict, env) -> DeepLearner:
        if meta["learner"] != getattr(cls, "name", None):
            raise ValueError(
                f"holds a {meta['learner']!r} learner, not a {getattr(cls, 'name', cls)!r}"
            )
        agents = hexapod_parallel_env(env).possible_agents
        if list(agents) != meta["agents"]:
            raise ValueError(f"saved for agents {meta['agents']}, the env has {agents}")
        hyperparameters = check.mapping("hyperparameters", meta["hyperparameters"])
        learner = cls(env, share=meta["share"], seed=meta["seed"], **hyperparameters)
        saved = [meta["observation_space"], meta["action_space"]]
        spaces = [repr(space) for space in learner.spaces]
        if spaces != saved:
            raise ValueError(f"saved for the spaces {saved}, the env gives {spaces}")
        network = learner._network()
        check_weights(data["policy"], network.state_dict())
        network.load_state_dict(data["policy"])
        learner._restore(meta)
        return learner

    @classmethod
    def _registered(cls, name: str) -> type[DeepLearner] | None:
        """The registered learner ``name``, if it is one of this base's kind."""
        from agents.registry import LEARNERS  # the registry names every learner module

        found = LEARNERS.get(name) if isinstance(name, str) else None
        return found if isinstance(found, type) and issubclass(found, cls) else None


class SharedDeepLearner(DeepLearner):
    """One network shared by every leg (parameter sharing); each leg acts on what it observes.

    The network's input is the leg's observation one-hot plus a one-hot of its table group:
    ``share="roles"`` (default: front / centre / rear, so mirrored legs share a policy), None
    (each leg its own indicator) or a mapping agent -> group. Every leg gets the robot's shared
    reward. Its greedy policy is a lookup table per group over the leg observation indices.
    """

    vec_env_class = LegVecEnv

    def __init__(
        self,
        env,
        *,
        share: str | Mapping[str, str] | None = "roles",
        seed: int | None = None,
        **hyperparameters: Any,
    ) -> None:
        super().__init__(env, share=share, seed=seed, **hyperparameters)

    def _vec_env_kwargs(self) -> dict[str, Any]:
        return {"groups": [self.layout.groups[a] for a in self.layout.agents]}

    @property
    def features(self) -> LegFeatures:
        """The :class:`~agents.sb3_adapter.LegFeatures` the network reads."""
        return LegFeatures(self.model, [self.layout.groups[a] for a in self.layout.agents])

    @property
    def spaces(self) -> tuple:
        """The network's input and action spaces (a sub-env's)."""
        return self.features.space, spaces.Discrete(self.model.n_actions)

    def _inputs(self, observations: Mapping) -> tuple[list[str], np.ndarray]:
        agents, index = self._agent_indices(observations)
        legs = np.array([self.layout.agents.index(a) for a in agents], dtype=np.int64)
        return agents, self.features.of_index(index, legs)

    def _to_agents(self, agents: list[str], actions: np.ndarray) -> dict:
        return dict(zip(agents, actions.tolist(), strict=True))

    def greedy_controller(self) -> LookupTableController:
        """Return the greedy action of every observation index of every group, as lookup tables."""
        tables = {}
        for key in self.layout.tables:
            leg = next(j for j, a in enumerate(self.layout.agents) if self.layout.groups[a] == key)
            n_obs = self.layout.table_shape(key)[0]
            inputs = self.features.of_index(np.arange(n_obs), np.full(n_obs, leg))
            tables[key] = self.greedy_actions(inputs)
        return LookupTableController(self.layout, tables)


class CentralDeepLearner(DeepLearner):
    """One network over the joint action: it sees the joint zones and picks every leg's action.

    ``share`` must be None (one network acts for the whole robot). ``act`` needs every agent's
    observation: it reads the joint zones from them (each leg observes itself first).

    Its greedy policy is a function of the joint state, :meth:`greedy_policy`. It is a per-leg
    cellular automaton only when every leg observes every leg (``coupling="full"``): then a leg's
    observation determines the joint state and :meth:`greedy_controller` gives one table per leg.
    Under sparse coupling a leg's action depends on legs it does not see, so there is no such
    controller, and :meth:`greedy_controller` raises.
    """

    vec_env_class = CentralVecEnv

    def _check_share(self, share):
        if share is not None:
            raise ValueError(
                f"share: a central learner is one network over the joint action; expected None, "
                f"got {share!r}"
            )
        return None

    def _saved_share(self):
        return None

    @property
    def spaces(self) -> tuple:
        """The network's input and action spaces (the joint zones and the joint action)."""
        return central_spaces(self.model)

    def _inputs(self, observations: Mapping) -> tuple[list[str], np.ndarray]:
        agents, index = self._agent_indices(observations)
        if len(agents) != len(self.layout.agents):
            missing = [a for a in self.layout.agents if a not in observations]
            raise ValueError(
                f"observations: a central learner needs every agent; missing {missing}"
            )
        self_radix = self.model.n_zones ** (self.model.obs_sizes - 1)
        return agents, (index // self_radix)[None]

    def _to_agents(self, agents: list[str], actions: np.ndarray) -> dict:
        return dict(zip(agents, self.model.decode_action(int(actions[0])).tolist(), strict=True))

    def greedy_policy(self) -> np.ndarray:
        """Return ``[S]`` the greedy joint action of every joint state (mixed radix, L1 first)."""
        n_states = self.model.n_states
        if n_states > MAX_GREEDY_STATES:
            raise ValueError(
                f"greedy_policy: {n_states} joint states are more than the {MAX_GREEDY_STATES} "
                "enumerated"
            )
        zones = self.model.decode_state(np.arange(n_states))
        return self.greedy_actions(zones)

    def greedy_controller(self) -> LookupTableController:
        """Return one table per leg, indexed by the leg's observation (needs full coupling; see the
        class docstring)."""
        blind = [
            a
            for a, k in zip(self.layout.agents, self.model.obs_sizes, strict=True)
            if k < self.model.n_legs
        ]
        if blind:
            raise ValueError(
                f"greedy_controller: legs {blind} do not observe every leg, so the central "
                "learner's joint policy is not a per-leg lookup table; use greedy_policy()"
            )
        policy = self.greedy_policy()
        zones = self.model.decode_state(np.arange(self.model.n_states))
        tables = np.empty((self.model.n_legs, self.model.n_states), dtype=np.int64)
        legs = np.arange(self.model.n_legs)
        tables[legs, self.model.observe_index(zones)] = self.model.decode_action(policy)
        return LookupTableController(
            self.layout, dict(zip(self.layout.agents, tables, strict=True))
        )


class TorchLearner(SharedDeepLearner):
    """The base of a plain-torch learner shared by every leg: write :meth:`policy` and ``learn``.

    The base builds :attr:`network`, an MLP (``net_arch``, ReLU) from
    :class:`~agents.sb3_adapter.LegFeatures` to one score per action, seeded from the learner's
    generator, and gives the rest of the surface: ``act`` (greedy: the highest score; exploring:
    an action drawn from the learner's generator with the probabilities ``softmax(scores)``), the
    greedy lookup tables, ``save`` / ``load`` (the network's state dict) and :meth:`training`
    (the robots of a ``learn`` run, its budget and callbacks).
    """

    def _build(self, venv: HexapodVecEnv, seed: int) -> None:
        torch.manual_seed(seed)
        widths = [self.features.size, *self.hyperparameters.net_arch]
        layers: list[torch.nn.Module] = []
        for width_in, width_out in itertools.pairwise(widths):
            layers += [torch.nn.Linear(width_in, width_out), torch.nn.ReLU()]
        self.network = torch.nn.Sequential(
            *layers, torch.nn.Linear(widths[-1], self.model.n_actions)
        )
        """The learner's network: features ``[B, size]`` -> scores ``[B, n_actions]``."""

    def _network(self) -> torch.nn.Module:
        return self.network

    def policy(self, inputs: torch.Tensor) -> torch.Tensor:
        """Return the scores ``[B, n_actions]`` (Q-values or logits) of the features ``inputs [B,
        size]`` (float32): what the subclass learns."""
        raise NotImplementedError

    def _policy_actions(self, inputs: np.ndarray, explore: bool) -> np.ndarray:
        with torch.no_grad():
            scores = self.policy(torch.as_tensor(inputs, dtype=torch.float32)).numpy()
        if not explore:
            return np.argmax(scores, axis=1)
        weights = np.exp(scores - scores.max(axis=1, keepdims=True))
        cumulative = np.cumsum(weights / weights.sum(axis=1, keepdims=True), axis=1)
        draws = self.rng.random((len(scores), 1))
        return np.minimum((cumulative < draws).sum(axis=1), scores.shape[1] - 1)
