"""Stable-Baselines3 DQN baselines on the hexapod: centralized and parameter-shared.

- :class:`CentralDQN` (``central_dqn``): one DQN over the joint action ``Discrete(M ** n_legs)``
  of the joint zones, on :class:`~agents.sb3_adapter.CentralVecEnv` with ``n_envs`` robots.
- :class:`SharedDQN` (``shared_dqn``): one DQN shared by every leg. Each (robot, leg) is a
  sub-env of :class:`~agents.sb3_adapter.LegVecEnv` that observes the leg's own observation
  (one-hot) and a one-hot of its table group (its role by default), acts with the leg's
  ``Discrete(M)`` and gets the robot's shared reward; the DQN acts for all legs of all robots in
  one batched call.

Both offer the learners' surface (``agents.registry``): ``__init__(env, *, share, seed,
**hyperparameters)``, ``act``, ``learn``, ``greedy_controller``, ``save`` / ``load``.

``env`` is always the hexapod's PettingZoo env (:class:`~hexapod_envs.parallel.HexapodParallelEnv`,
e.g. ``pettingzoo.make("parallel", "hexapod_envs/Kafka-v0")``), as for every learner; ``learn``
reads its configuration and ``max_cycles`` and steps ``n_envs`` copies of its robot in the batched
model (so it need not be reset; its own state is not touched).

Counting. ``steps`` / ``num_timesteps`` count robot steps, as a tabular learner's count steps of
its env; SB3's own counters (``learning_starts``, ``target_update_interval``, ``buffer_size``)
count transitions, of which the shared DQN makes ``n_legs`` per robot step. A budget is rounded up
to whole steps of the batch (``n_envs`` robot steps). An ``episodes`` budget schedules exploration
over ``episodes * max_cycles`` steps and stops when that many episodes have ended.

Callbacks (:mod:`agents.callbacks`) see every robot step as a PettingZoo transition (dicts keyed
by agent, observations in the env's ``obs_type``), robot by robot within each batch step, and every
finished episode; with ``n_envs > 1`` the robots' streams interleave, so curves that assume one
stream of steps (``CurveRecorder.run_odometer``) need ``n_envs=1``.

Seeds. The learner's generator (seeded by ``seed``) draws the seed of the networks at construction
and a fresh seed for SB3 at every ``learn`` (SB3 seeds Python's, numpy's and torch's global
generators and the batch, whose one generator takes that seed itself, not ``seed + i``), and
drives ``act(explore=True)``. So a run is determined by ``seed``.

Loading never unpickles: SB3's own ``.zip`` stores its hyperparameters and spaces with cloudpickle,
and ``DQN.load`` unpickles them (``save_util.json_to_data`` calls ``cloudpickle.loads``). A saved
learner is one ``torch.save`` file holding only the policy's state dict (the online and target
Q-networks) and a JSON string of metadata; :meth:`DQNBaseline.load` reads it with
``torch.load(weights_only=True, mmap=True)``, after checking that it is the stored zip
``torch.save`` writes (so no tensor holds more than the file) and that the networks it declares
fit in it; each tensor is checked against the networks before it is copied. The replay buffer
and the optimiser's state are not saved: a loaded learner acts exactly as the saved one, and
further training starts a new buffer.
"""

from __future__ import annotations

import io
import itertools
import json
import pickle
import zipfile
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from dataclasses import asdict, dataclass, fields
from pathlib import Path
from typing import Any, ClassVar

import numpy as np
import torch
from stable_baselines3 import DQN
from stable_baselines3.common.callbacks import BaseCallback

from agents.callbacks import Callback, CallbackList
from agents.controller import LookupTableController
from agents.episodes import Episode, Transition
from agents.layout import TableLayout, check_env_matches
from agents.sb3_adapter import CentralVecEnv, HexapodVecEnv, LegVecEnv, RobotStep
from agents.training import Budget, callback_of
from hexapod_envs import validation as check
from hexapod_envs.files import naming_the_file, parse_json, regular_file, write_atomically
from hexapod_envs.observations import observe
from hexapod_envs.parallel import HexapodParallelEnv

FORMAT = "hexapod-gaits/sb3-dqn"
FORMAT_VERSION = 1
MAX_GREEDY_STATES = 1 << 20
"""``greedy_policy`` enumerates the joint states only up to this many."""
MAX_FILE_BYTES = 2**30
"""The largest saved learner read (1 GiB): the networks' float32 weights, twice (online and
target), stored uncompressed."""
MAX_METADATA_BYTES = 16 * 2**20
"""The largest pickled part of a saved learner (its metadata string and the state dict's keys)."""


def _check_archive(path: Path) -> None:
    """Refuse a file that is not the zip ``torch.save`` writes: its members stored (never
    compressed, so no tensor holds more bytes than the file) and its pickle within
    :data:`MAX_METADATA_BYTES`; the tensors are then mapped, not read, and only those that fit
    the model are copied."""
    try:
        with zipfile.ZipFile(path) as archive:
            members = archive.infolist()
    except (zipfile.BadZipFile, OSError, EOFError) as error:
        raise ValueError(
            f"{path}: not a DQN baseline file (not a torch zip file: {error})"
        ) from None
    for member in members:
        if member.compress_type != zipfile.ZIP_STORED:
            raise ValueError(
                f"{path}: not a DQN baseline file (its member {member.filename} is compressed; "
                "torch.save stores them)"
            )
        if member.filename.endswith("data.pkl") and member.file_size > MAX_METADATA_BYTES:
            raise ValueError(
                f"{path}: not a DQN baseline file (its {member.filename} has {member.file_size} "
                f"bytes, more than {MAX_METADATA_BYTES})"
            )


def _check_weights(saved: Any, model: Mapping[str, torch.Tensor]) -> None:
    """Refuse saved weights (mapped, not yet read) that are not the model's: other names, shapes or
    dtypes."""
    if not isinstance(saved, dict):
        raise ValueError(f"policy: expected a table of tensors, got {saved!r:.80}")
    if set(saved) != set(model):
        missing, unknown = sorted(set(model) - set(saved)), sorted(set(saved) - set(model), key=str)
        raise ValueError(f"policy: tensors missing {missing}, unknown {unknown!r:.200}")
    for name, tensor in model.items():
        found = saved[name]
        if not isinstance(found, torch.Tensor) or (found.shape, found.dtype) != (
            tensor.shape,
            tensor.dtype,
        ):
            what = (
                f"shape {tuple(found.shape)} of {found.dtype}"
                if isinstance(found, torch.Tensor)
                else f"a {type(found).__name__}"
            )
            raise ValueError(
                f"policy: {name} has {what}, the model has {tuple(tensor.shape)} of {tensor.dtype}"
            )


def _check_declared_size(hyperparameters: DQNHyperparameters, file_bytes: int) -> None:
    """Refuse networks (``net_arch``) whose weights the file is too small to hold, before they are
    built: each of the two Q-networks has at least ``sum(w_i * w_(i+1)) + 2 * sum(w_i)`` float32
    weights (one input and one output at least)."""
    arch = hyperparameters.net_arch
    weights = sum(a * b for a, b in itertools.pairwise(arch)) + 2 * sum(arch)
    if 2 * 4 * weights > file_bytes:
        raise ValueError(
            f"hyperparameters: net_arch {list(arch)} needs at least {8 * weights} bytes of "
            f"weights, the file has {file_bytes}"
        )


@dataclass(frozen=True)
class DQNHyperparameters:
    """The hyperparameters of the DQN baselines, validated on construction (ValueError naming the
    bad one). All but ``n_envs``, ``net_arch`` and ``torch_threads`` are SB3's ``DQN`` arguments."""

    n_envs: int = 8
    """Robots stepped at once (the shared DQN has ``n_envs * n_legs`` sub-envs)."""
    learning_rate: float = 1e-3
    """Adam's step size."""
    buffer_size: int = 50_000
    """Replay buffer capacity, in transitions."""
    learning_starts: int = 500
    """Transitions of uniformly random actions before the first update (in every ``learn``)."""
    batch_size: int = 64
    """Transitions per gradient step."""
    gamma: float = 0.9
    """Discount, in ``[0, 1)``."""
    n_steps: int = 1
    """Steps of reward summed into each update's target (n-step returns; 1: one-step Q-learning).
    They are cut at an episode's end and bootstrap past a time limit, as one-step targets."""
    tau: float = 1.0
    """Target network update coefficient (1: hard copy)."""
    train_freq: int = 1
    """Batch steps between updates."""
    gradient_steps: int = 4
    """Gradient steps per update (4: the shared DQN finds the tripod in a few thousand steps)."""
    target_update_interval: int = 250
    """Transitions between target network updates."""
    exploration_fraction: float = 0.5
    """Fraction of a ``learn`` budget over which epsilon falls linearly."""
    exploration_initial_eps: float = 1.0
    """Epsilon at the start of a ``learn`` run."""
    exploration_final_eps: float = 0.05
    """Epsilon after ``exploration_fraction`` of the run."""
    independent_exploration: bool = True
    """Each sub-env (a robot for the central DQN, a leg for the shared one) explores on its own
    coin of probability epsilon, as the paper's legs each explore with ``p_explore``; False: SB3's
    DQN, one coin for the whole batch (every leg of every robot random, or none)."""
    max_grad_norm: float = 10.0
    """Gradient clipping norm."""
    net_arch: tuple[int, ...] = (64, 64)
    """Hidden layer widths of the Q-network (an MLP)."""
    torch_threads: int = 1
    """Torch threads while building, training and acting (small networks are fastest on one:
    a 2-thread pool makes a single forward pass ~30 times slower on 2 cores)."""

    def __post_init__(self) -> None:
        counts = ("n_envs", "buffer_size", "batch_size", "train_freq", "gradient_steps", "n_steps")
        for name in counts:
            check.integer(name, getattr(self, name), 1)
        check.integer("target_update_interval", self.target_update_interval, 1)
        check.integer("learning_starts", self.learning_starts, 0)
        check.integer("torch_threads", self.torch_threads, 1)
        check.number("learning_rate", self.learning_rate, 0.0, np.inf, low_open=True)
        check.number("gamma", self.gamma, 0.0, 1.0, high_open=True)
        check.number("tau", self.tau, 0.0, 1.0, low_open=True)
        check.number("max_grad_norm", self.max_grad_norm, 0.0, np.inf, low_open=True)
        for name in ("exploration_fraction", "exploration_initial_eps", "exploration_final_eps"):
            check.number(name, getattr(self, name), 0.0, 1.0)
        check.flag("independent_exploration", self.independent_exploration)
        arch = self.net_arch
        if not isinstance(arch, (tuple, list)) or not all(
            check.is_integer(w) and w >= 1 for w in arch
        ):
            raise ValueError(f"net_arch: expected a sequence of positive integers, got {arch!r}")
        object.__setattr__(self, "net_arch", tuple(int(w) for w in arch))

    @classmethod
    def from_kwargs(cls, kwargs: Mapping[str, Any]) -> DQNHyperparameters:
        names = [f.name for f in fields(cls)]
        unknown = sorted(set(kwargs) - set(names))
        if unknown:
            raise ValueError(
                f"unknown hyperparameter(s) {unknown}; the hyperparameters are {names}"
            )
        return cls(**kwargs)

    def sb3_kwargs(self) -> dict[str, Any]:
        """The arguments of SB3's ``DQN``."""
        own = ("n_envs", "net_arch", "torch_threads", "independent_exploration")
        kwargs = {k: v for k, v in asdict(self).items() if k not in own}
        return {**kwargs, "policy_kwargs": {"net_arch": list(self.net_arch)}}

    def to_dict(self) -> dict[str, Any]:
        return {**asdict(self), "net_arch": list(self.net_arch)}


@contextmanager
def torch_threads(n: int) -> Iterator[None]:
    """Run with ``n`` torch threads, then restore the previous number."""
    before = torch.get_num_threads()
    torch.set_num_threads(n)
    try:
        yield
    finally:
        torch.set_num_threads(before)


class IndependentExplorationDQN(DQN):
    """SB3's DQN, but epsilon-greedy per sub-env: while learning, each sub-env takes a uniformly
    random action with probability epsilon on its own draw (SB3's ``DQN.predict`` draws one for
    the whole batch). The draws come from a generator seeded with SB3's seed
    (:meth:`set_random_seed`); greedy predictions (``deterministic=True``) are SB3's."""

    def set_random_seed(self, seed: int | None = None) -> None:
        super().set_random_seed(seed)
        self.explore_rng = np.random.default_rng(seed)

    def predict(self, observation, state=None, episode_start=None, deterministic=False):
        actions, state = self.policy.predict(observation, state, episode_start, deterministic)
        if not deterministic:
            rng = self.explore_rng
            random = rng.integers(0, self.action_space.n, size=actions.shape)
            actions = np.where(rng.random(actions.shape) < self.exploration_rate, random, actions)
        return actions, state


def hexapod_parallel_env(env: Any) -> HexapodParallelEnv:
    """``env`` as the hexapod's PettingZoo env, else a ValueError."""
    base = getattr(env, "unwrapped", env)
    if not isinstance(base, HexapodParallelEnv):
        raise ValueError(
            "env: the DQN baselines step the hexapod's batched model and need its PettingZoo env "
            "(hexapod_envs.parallel_env(...) or pettingzoo.make('parallel', "
            f"'hexapod_envs/Kafka-v0')), got {env!r}"
        )
    return base


class _CallbackBridge(BaseCallback):
    """Feeds each batch step that SB3 takes to the learner's callbacks (:mod:`agents.callbacks`)."""

    def __init__(self, learner: DQNBaseline, callback: CallbackList, env: HexapodParallelEnv):
        super().__init__()
        self.learner, self.callback, self.env = learner, callback, env

    def _on_step(self) -> bool:
        return self.learner._after_batch_step(self.training_env.last_step, self.callback, self.env)


class DQNBaseline:
    """What both DQN baselines share: hyperparameters, seeding, ``learn``, callbacks, save / load.

    A subclass gives its ``VecEnv`` view, how it reads observations, and its greedy policy.

    Args:
        env: the hexapod's PettingZoo env (only its agents, spaces and configuration are read).
        share: how agents share tables (:meth:`agents.layout.TableLayout.from_env`); what it means
            for each baseline is in its docstring.
        seed: seeds the learner's generator (see the module docstring).
        hyperparameters: :class:`DQNHyperparameters` fields.
    """

    name: ClassVar[str]
    vec_env_class: ClassVar[type[HexapodVecEnv]]

    def __init__(
        self,
        env,
        *,
        share: str | Mapping[str, str] | None = None,
        seed: int | None = None,
        **hyperparameters: Any,
    ) -> None:
        env = hexapod_parallel_env(env)
        self.hyperparameters = DQNHyperparameters.from_kwargs(hyperparameters)
        self.seed = check.seed("seed", seed)
        self.rng = np.random.default_rng(self.seed)
        self.layout = TableLayout.from_env(env, self._check_share(share))
        self.model = env.model
        self.num_timesteps = 0
        self.num_episodes = 0
        self.budget = Budget("steps", 1)
        h = self.hyperparameters
        with torch_threads(h.torch_threads):
            sb3_class = IndependentExplorationDQN if h.independent_exploration else DQN
            self.dqn = sb3_class(
                "MlpPolicy",
                self._vec_env(env, None),
                seed=self._draw_seed(),
                device="cpu",
                **h.sb3_kwargs(),
            )

    # -- what a subclass writes ------------------------------------------------------------------
    def _check_share(self, share):
        return share

    def _vec_env_kwargs(self) -> dict[str, Any]:
        return {}

    def _q_inputs(self, observations: Mapping) -> tuple[list[str], np.ndarray]:
        """The agents observed and the Q-network inputs to compute their actions from."""
        raise NotImplementedError

    def _actions(self, agents: list[str], q: np.ndarray, explore: bool) -> dict:
        raise NotImplementedError

    def greedy_controller(self) -> LookupTableController:
        raise NotImplementedError

    # -- acting ----------------------------------------------------------------------------------
    @property
    def p_explore(self) -> float:
        """SB3's epsilon now (its schedule spans the current ``learn`` budget)."""
        return float(self.dqn.exploration_rate)

    def q_values(self, inputs: np.ndarray) -> np.ndarray:
        """The Q-network's values ``[B, n_actions]`` of a batch of its inputs."""
        self.dqn.policy.set_training_mode(False)
        with torch_threads(self.hyperparameters.torch_threads), torch.no_grad():
            q = self.dqn.q_net(torch.as_tensor(inputs, device=self.dqn.device))
        return q.cpu().numpy()

    def act(self, observations: Mapping, explore: bool = True) -> dict:
        """Epsilon-greedy (``explore=True``, epsilon ``p_explore``) or greedy actions (ties: the
        lowest action) for the agents in ``observations`` (the env's observations)."""
        agents, inputs = self._q_inputs(observations)
        return self._actions(agents, self.q_values(inputs), explore)

    def _agent_indices(self, observations: Mapping) -> tuple[list[str], np.ndarray]:
        """The observed agents in agent order and their flat observation indices (the ``index``
        observation, self most significant); a ValueError for an unknown agent or a value
        outside its space."""
        agents, _ = self.layout.agents_in(observations, "observations")
        return agents, self.layout.flat(agents, observations, "observations", "observations")

    # -- learning --------------------------------------------------------------------------------
    def _draw_seed(self) -> int:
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

    def learn(
        self,
        env,
        episodes: int | None = None,
        steps: int | None = None,
        callbacks: Callback | list[Callback] | None = None,
        progress_bar: bool = False,
        reset_options: dict | None = None,
    ) -> DQNBaseline:
        """Train on ``env``'s robot for ``episodes`` episodes or ``steps`` robot steps (give one).

        Every episode starts from ``reset_options["init"]`` if given (else the env's ``init``).
        The exploration schedule and SB3's ``learning_starts`` warm-up span this run; the replay
        buffer and the networks carry over between runs. Training stops early when a callback
        returns False.
        """
        env = hexapod_parallel_env(env)
        check_env_matches(self.layout, env)
        budget = Budget.of(episodes, steps)
        robot_steps = budget.total * (1 if budget.unit == "steps" else env.max_cycles)
        callback = callback_of(callbacks, progress_bar)
        venv = self._vec_env(env, reset_options)
        self.budget = budget
        callback.init_callback(self)
        callback.on_training_start()
        with torch_threads(self.hyperparameters.torch_threads):
            self.dqn.set_env(venv)
            self.dqn.set_random_seed(self._draw_seed())
            self.dqn.learn(
                robot_steps * venv.envs_per_robot,
                callback=_CallbackBridge(self, callback, env),
                reset_num_timesteps=True,
            )
        callback.on_training_end()
        return self

    def _after_batch_step(
        self, step: RobotStep, callback: CallbackList, env: HexapodParallelEnv
    ) -> bool:
        """Count a batch step and tell the callbacks; False stops training."""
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
            "format": FORMAT,
            "version": FORMAT_VERSION,
            "learner": self.name,
            "hyperparameters": self.hyperparameters.to_dict(),
            "share": self._saved_share(),
            "seed": self.seed,
            "agents": list(self.layout.agents),
            "observation_space": repr(self.dqn.observation_space),
            "action_space": repr(self.dqn.action_space),
            "num_timesteps": self.num_timesteps,
            "num_episodes": self.num_episodes,
            "budget": self.budget.to_saved(),
            "exploration_rate": self.p_explore,
            "rng": self.rng.bit_generator.state,
        }

    def _saved_share(self):
        return dict(self.layout.groups)

    def save(self, path: str | Path) -> None:
        """Write the Q-networks and the metadata with ``torch.save`` (atomically; no pickled
        objects, see the module docstring)."""
        buffer = io.BytesIO()
        policy = {key: value.cpu() for key, value in self.dqn.policy.state_dict().items()}
        torch.save({"metadata": json.dumps(self._metadata()), "policy": policy}, buffer)
        write_atomically(path, lambda file: file.write(buffer.getvalue()))

    @classmethod
    def load(cls, path: str | Path, env) -> DQNBaseline:
        """Read a learner written by :meth:`save`, for ``env`` (whose spaces it must fit).

        Called on :class:`DQNBaseline` itself, the class is the one the file names."""
        path = regular_file(path, "a DQN baseline file", MAX_FILE_BYTES)
        _check_archive(path)
        try:
            data = torch.load(path, map_location="cpu", weights_only=True, mmap=True)
        except (RuntimeError, pickle.UnpicklingError, EOFError, OSError, ValueError) as error:
            why = str(error) or type(error).__name__
            raise ValueError(f"{path}: not a DQN baseline file ({why})") from None
        if not isinstance(data, dict) or not isinstance(data.get("metadata"), str):
            raise ValueError(f"{path}: not a DQN baseline file (no metadata)")
        try:
            meta = parse_json(data["metadata"])
        except ValueError as error:
            raise ValueError(f"{path}: not a DQN baseline file (metadata: {error})") from None
        check.file_format(path, meta, FORMAT, FORMAT_VERSION, "a DQN baseline file")
        with naming_the_file(path):
            hyperparameters = check.mapping("hyperparameters", meta["hyperparameters"])
            _check_declared_size(DQNHyperparameters(**hyperparameters), path.stat().st_size)
            return cls._from_saved(meta, data, env)

    @classmethod
    def _from_saved(cls, meta: dict, data: dict, env) -> DQNBaseline:
        learner_cls = BASELINES.get(meta["learner"]) if cls is DQNBaseline else cls
        if learner_cls is None or meta["learner"] != learner_cls.name:
            raise ValueError(
                f"holds a {meta['learner']!r} learner, not a {getattr(cls, 'name', cls)!r}"
            )
        agents = hexapod_parallel_env(env).possible_agents
        if list(agents) != meta["agents"]:
            raise ValueError(f"saved for agents {meta['agents']}, the env has {agents}")
        hyperparameters = check.mapping("hyperparameters", meta["hyperparameters"])
        learner = learner_cls(env, share=meta["share"], seed=meta["seed"], **hyperparameters)
        saved = [meta["observation_space"], meta["action_space"]]
        spaces = [repr(learner.dqn.observation_space), repr(learner.dqn.action_space)]
        if spaces != saved:
            raise ValueError(f"saved for the spaces {saved}, the env gives {spaces}")
        _check_weights(data["policy"], learner.dqn.policy.state_dict())
        learner.dqn.policy.load_state_dict(data["policy"])
        learner.num_timesteps = check.integer("num_timesteps", meta["num_timesteps"], 0)
        learner.num_episodes = check.integer("num_episodes", meta["num_episodes"], 0)
        learner.budget = Budget.from_saved(meta["budget"])
        learner.dqn.exploration_rate = check.number(
            "exploration_rate", meta["exploration_rate"], 0.0, 1.0
        )
        check.restore_state(learner.rng, meta["rng"])
        return learner


class CentralDQN(DQNBaseline):
    """One SB3 DQN over the joint action: it sees the joint zones and picks every leg's action.

    ``share`` must be None (one network acts for the whole robot). ``act`` needs every agent's
    observation: it reads the joint zones from them (each leg observes itself first).

    Its greedy policy is a function of the joint state, :meth:`greedy_policy`. It is a per-leg
    cellular automaton only when every leg observes every leg (``coupling="full"``): then a leg's
    observation determines the joint state and :meth:`greedy_controller` gives one table per leg.
    Under sparse coupling a leg's action depends on legs it does not see, so there is no such
    controller, and :meth:`greedy_controller` raises.
    """

    name = "central_dqn"
    vec_env_class = CentralVecEnv

    def _check_share(self, share):
        if share is not None:
            raise ValueError(
                f"share: the central DQN is one network over the joint action; expected None, "
                f"got {share!r}"
            )
        return None

    def _saved_share(self):
        return None

    def _q_inputs(self, observations: Mapping) -> tuple[list[str], np.ndarray]:
        agents, index = self._agent_indices(observations)
        if len(agents) != len(self.layout.agents):
            missing = [a for a in self.layout.agents if a not in observations]
            raise ValueError(f"observations: the central DQN needs every agent; missing {missing}")
        self_radix = self.model.n_zones ** (self.model.obs_sizes - 1)
        return agents, (index // self_radix)[None]

    def _actions(self, agents: list[str], q: np.ndarray, explore: bool) -> dict:
        joint = int(np.argmax(q[0]))
        if explore and self.rng.random() < self.p_explore:
            joint = int(self.rng.integers(0, self.model.n_joint_actions))
        legs = self.model.decode_action(joint).tolist()
        return dict(zip(agents, legs, strict=True))

    def greedy_policy(self) -> np.ndarray:
        """``[S]`` the greedy joint action of every joint state (mixed radix, L1 first)."""
        n_states = self.model.n_states
        if n_states > MAX_GREEDY_STATES:
            raise ValueError(
                f"greedy_policy: {n_states} joint states are more than the {MAX_GREEDY_STATES} "
                "enumerated"
            )
        zones = self.model.decode_state(np.arange(n_states))
        return np.argmax(self.q_values(zones), axis=1)

    def greedy_controller(self) -> LookupTableController:
        """One table per leg, indexed by the leg's observation (needs full coupling; see the
        class docstring)."""
        blind = [
            a
            for a, k in zip(self.layout.agents, self.model.obs_sizes, strict=True)
            if k < self.model.n_legs
        ]
        if blind:
            raise ValueError(
                f"greedy_controller: legs {blind} do not observe every leg, so the central "
                "DQN's joint policy is not a per-leg lookup table; use greedy_policy()"
            )
        policy = self.greedy_policy()
        zones = self.model.decode_state(np.arange(self.model.n_states))
        tables = np.empty((self.model.n_legs, self.model.n_states), dtype=np.int64)
        legs = np.arange(self.model.n_legs)
        tables[legs, self.model.observe_index(zones)] = self.model.decode_action(policy)
        return LookupTableController(
            self.layout, dict(zip(self.layout.agents, tables, strict=True))
        )


class SharedDQN(DQNBaseline):
    """One SB3 DQN shared by every leg (parameter sharing); each leg acts on what it observes.

    The network's input is the leg's observation one-hot plus a one-hot of its table group:
    ``share="roles"`` (default: front / centre / rear, the paper's ``Q_f, Q_c, Q_r``, so mirrored
    legs share a policy), None (each leg its own indicator) or a mapping agent -> group. Every leg
    gets the robot's shared reward and learns as an independent learner.

    Its greedy policy is a lookup table per group over the leg observation indices:
    :meth:`greedy_controller`.
    """

    name = "shared_dqn"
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
    def features(self):
        """The :class:`~agents.sb3_adapter.LegFeatures` the network reads."""
        return self.dqn.get_env().features

    def _q_inputs(self, observations: Mapping) -> tuple[list[str], np.ndarray]:
        agents, index = self._agent_indices(observations)
        legs = np.array([self.layout.agents.index(a) for a in agents], dtype=np.int64)
        return agents, self.features.of_index(index, legs)

    def _actions(self, agents: list[str], q: np.ndarray, explore: bool) -> dict:
        actions = np.argmax(q, axis=1)
        if explore:
            random = self.rng.integers(0, self.model.n_actions, size=len(agents))
            actions = np.where(self.rng.random(len(agents)) < self.p_explore, random, actions)
        return dict(zip(agents, actions.tolist(), strict=True))

    def greedy_controller(self) -> LookupTableController:
        """The greedy action of every observation index of every group, as lookup tables."""
        tables = {}
        for key in self.layout.tables:
            leg = next(j for j, a in enumerate(self.layout.agents) if self.layout.groups[a] == key)
            n_obs = self.layout.table_shape(key)[0]
            inputs = self.features.of_index(np.arange(n_obs), np.full(n_obs, leg))
            tables[key] = np.argmax(self.q_values(inputs), axis=1)
        return LookupTableController(self.layout, tables)


BASELINES: dict[str, type[DQNBaseline]] = {cls.name: cls for cls in (CentralDQN, SharedDQN)}
"""The DQN baselines by name."""
