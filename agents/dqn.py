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
fit in it; each tensor is checked against the networks before it is copied
(:mod:`agents.torch_files`). The replay buffer and the optimiser's state are not saved: a loaded
learner acts exactly as the saved one, and further training starts a new buffer.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
import torch
from stable_baselines3 import DQN

from agents.deep import hyperparameters_of, net_arch, torch_threads
from agents.sb3_adapter import HexapodVecEnv
from agents.sb3_learner import CentralSB3Learner, SB3Learner, SharedSB3Learner
from hexapod_envs import validation as check

FORMAT = "hexapod-gaits/sb3-dqn"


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
        object.__setattr__(self, "net_arch", net_arch(self.net_arch))

    def sb3_kwargs(self) -> dict[str, Any]:
        """Return the arguments of SB3's ``DQN``."""
        own = ("n_envs", "net_arch", "torch_threads", "independent_exploration")
        kwargs = {k: v for k, v in asdict(self).items() if k not in own}
        return {**kwargs, "policy_kwargs": {"net_arch": list(self.net_arch)}}

    def to_dict(self) -> dict[str, Any]:
        return {**asdict(self), "net_arch": list(self.net_arch)}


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


class DQNBaseline(SB3Learner):
    """What both DQN baselines share: :class:`DQNHyperparameters`, epsilon-greedy acting on the
    Q-network, and the exploration rate in their files; the rest is :class:`SB3Learner`'s.

    Args:
        env: the hexapod's PettingZoo env (only its agents, spaces and configuration are read).
        share: how agents share tables (:meth:`agents.layout.TableLayout.from_env`); what it means
            for each baseline is in its docstring.
        seed: seeds the learner's generator (see the module docstring).
        hyperparameters: :class:`DQNHyperparameters` fields.
    """

    algorithm = DQN
    file_format = FORMAT
    file_description = "a DQN baseline file"
    saved_networks = 2  # the online and the target Q-networks

    @classmethod
    def _hyperparameters(cls, kwargs: Mapping[str, Any]) -> DQNHyperparameters:
        return hyperparameters_of(DQNHyperparameters, kwargs)

    def _build(self, venv: HexapodVecEnv, seed: int) -> None:
        h = self.hyperparameters
        sb3_class = IndependentExplorationDQN if h.independent_exploration else DQN
        self.sb3 = sb3_class("MlpPolicy", venv, seed=seed, device="cpu", **h.sb3_kwargs())

    @property
    def dqn(self) -> DQN:
        """The SB3 DQN (the learner's ``sb3``)."""
        return self.sb3

    @property
    def p_explore(self) -> float:
        """SB3's epsilon now (its schedule spans the current ``learn`` budget)."""
        return float(self.sb3.exploration_rate)

    def q_values(self, inputs: np.ndarray) -> np.ndarray:
        """Return the Q-network's values ``[B, n_actions]`` of a batch of its inputs."""
        self.sb3.policy.set_training_mode(False)
        with torch_threads(self.hyperparameters.torch_threads), torch.no_grad():
            q = self.sb3.q_net(torch.as_tensor(inputs, device=self.sb3.device))
        return q.cpu().numpy()

    def _policy_actions(self, inputs: np.ndarray, explore: bool) -> np.ndarray:
        """Epsilon-greedy (``explore``, epsilon ``p_explore``, drawn from the learner's generator)
        or greedy actions (ties: the lowest action) of the Q-network."""
        actions = np.argmax(self.q_values(inputs), axis=1)
        if explore:
            n = len(actions)
            random = self.rng.integers(0, int(self.sb3.action_space.n), size=n)
            actions = np.where(self.rng.random(n) < self.p_explore, random, actions)
        return actions

    def _metadata(self) -> dict[str, Any]:
        return {**super()._metadata(), "exploration_rate": self.p_explore}

    def _restore(self, meta: dict) -> None:
        super()._restore(meta)
        rate = check.number("exploration_rate", meta["exploration_rate"], 0.0, 1.0)
        self.sb3.exploration_rate = rate


class CentralDQN(CentralSB3Learner, DQNBaseline):
    """One SB3 DQN over the joint action: it sees the joint zones and picks every leg's action
    (:class:`~agents.sb3_learner.CentralSB3Learner`: ``share`` None, the greedy joint policy
    and, under full coupling, per-leg tables)."""

    name = "central_dqn"


class SharedDQN(SharedSB3Learner, DQNBaseline):
    """One SB3 DQN shared by every leg (parameter sharing); each leg acts on what it observes
    (:class:`~agents.sb3_learner.SharedSB3Learner`: the leg's observation one-hot and its group,
    ``share="roles"`` by default, the paper's ``Q_f, Q_c, Q_r``; a greedy table per group)."""

    name = "shared_dqn"


BASELINES: dict[str, type[DQNBaseline]] = {cls.name: cls for cls in (CentralDQN, SharedDQN)}
"""The DQN baselines by name."""
