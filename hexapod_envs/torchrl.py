"""The hexapod as a batched TorchRL environment, over the package's batched robots.

``make_env("Kafka", num_envs=10)`` (a preset, ``"KafkaPhysics"`` for the MuJoCo body,
``"KafkaPhysicsContinuous"`` for the body's continuous face, or a registered id such as
``"hexapod_envs/Kafka-v0"``; keyword options override the preset's) is an ``EnvBase`` of batch
size ``[num_envs]`` whose robots step as one array (``Robots.step``), as BenchMARL and TorchRL's
multi-agent losses want it:

- one agent group, ``"legs"``, holding every leg (``group_map`` maps other group names to lists
  of legs, each leg in one group);
- ``(group, "observation")``: float32 ``[num_envs, legs, D]``, every leg's ``"padded"`` view (its
  observed zones one-hot, padded to the widest leg, then its role one-hot): one shared network
  fits every leg;
- ``(group, "action")``: the legs' basis behaviours, ``Categorical`` int64 ``[num_envs, legs]``;
- ``(group, "reward")``: the robot's shared reward for every leg, float32 ``[num_envs, legs, 1]``;
- ``"state"``: float32 ``[num_envs, n_legs * n_zones]``, the joint zones one-hot, for mixers
  (QMIX, VDN) and central critics (MAPPO);
- ``("info", key)`` for ``odometer``, ``displacement`` (float32) and ``fallen`` (bool),
  ``[num_envs]``: numeric infos only;
- ``done`` / ``terminated`` / ``truncated`` at the root and per group: an episode ends after the
  preset's ``max_cycles`` steps (truncated) or at a fall with ``terminate_on_fall``.

On the continuous face (:class:`ContinuousTorchEnv`) a leg's observation is its continuous
observation (:class:`~hexapod_envs.physics.continuous.ContinuousBody`: its joints, the torso's
readings, its coupled legs' angles), padded with zeros to the widest leg's, then its role
one-hot; its action is ``Bounded(-1, 1)`` float32 ``[num_envs, legs, 2]`` (its swing and lift
servo targets, held for ``control_period``); ``state`` is every joint's angle and velocity and
the torso's readings.

Finished robots are reset by TorchRL's mask (``_reset`` with ``"_reset"``, the robots'
``reset(rng, init, mask)``); the others go on. ``set_seed(s)`` seeds one generator for the
batch, so a batch of one draws what the PettingZoo env reset with seed ``s`` draws (and steps
bit for bit as it does under TorchRL's ``PettingZooWrapper``). Needs the ``[marl]`` extra.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import torch
from pettingzoo.utils import BaseParallelWrapper
from tensordict import TensorDict, TensorDictBase
from torchrl.data import Bounded, Categorical, Composite, Unbounded
from torchrl.envs import EnvBase

from hexapod_envs import validation as check
from hexapod_envs.backend import KINEMATIC, Backend
from hexapod_envs.morphology import ROLES
from hexapod_envs.observations import PaddedViews, role_onehot, zones_onehot
from hexapod_envs.presets import DISCRETE_ONLY, PRESETS
from hexapod_envs.registration import CONTINUOUS, PHYSICS
from hexapod_envs.simulator import StepOutcome

GROUP = "legs"
"""The one agent group of the default ``group_map``."""
INFO_KEYS = ("odometer", "displacement", "fallen")


def resolve_env(env: str) -> tuple[str, Backend, bool]:
    """Return the preset, the backend and whether it is the continuous face, of a preset name
    (``"Kafka"``, ``"KafkaPhysics"``, ``"KafkaPhysicsContinuous"``) or of a registered id
    (``"hexapod_envs/Kafka-v0"``); a ValueError naming the ones there are."""
    name = env.removeprefix("hexapod_envs/").removesuffix("-v0") if isinstance(env, str) else env
    continuous = isinstance(name, str) and name.endswith(CONTINUOUS)
    physics = continuous or (isinstance(name, str) and name.endswith(PHYSICS))
    preset = name.removesuffix(CONTINUOUS if continuous else PHYSICS) if physics else name
    if preset not in PRESETS:
        names = [*PRESETS, *(p + PHYSICS for p in PRESETS), *(p + CONTINUOUS for p in PRESETS)]
        raise ValueError(f"env: expected a preset of {names} or its registered id, got {env!r}")
    if not physics:
        return preset, KINEMATIC, False
    if continuous:
        from hexapod_envs.physics.continuous import CONTINUOUS as CONTINUOUS_BACKEND

        return preset, CONTINUOUS_BACKEND, True
    from hexapod_envs.physics.backend import PHYSICS as PHYSICS_BACKEND  # imports mujoco

    return preset, PHYSICS_BACKEND, False


def make_env(
    env: str = "Kafka", num_envs: int = 1, *, group_map: Mapping[str, Sequence[str]] | None = None,
    device: str = "cpu", **options: Any,
) -> HexapodTorchEnv:  # fmt: skip
    """Return ``num_envs`` robots of ``env`` (a preset or its registered id, kinematic, physics or
    the body's continuous face) as a batched TorchRL env (see the module docstring); ``options``
    override the preset's (``max_cycles`` its episode length; ``control_period`` the continuous
    face's, as its envs take it).

    Raises:
        ValueError: an unknown env, a bad ``num_envs``, ``group_map`` or option.
    """
    preset, backend, continuous = resolve_env(env)
    spec = PRESETS[preset]
    options = {**spec.options(DISCRETE_ONLY if continuous else ()), **options}
    max_cycles = check.integer("max_cycles", options.pop("max_cycles", spec.max_cycles), 1)
    if not continuous:
        options.pop("obs_type", None)  # the observation here is always the padded view
        robots = backend.robots(options, check.integer("num_envs", num_envs, 1))
        return HexapodTorchEnv(robots, max_cycles, group_map=group_map, device=device)
    control_period = options.pop("control_period", None)
    robots = backend.robots(options, check.integer("num_envs", num_envs, 1))
    return ContinuousTorchEnv(
        robots, max_cycles, control_period, group_map=group_map, device=device
    )


class HexapodTorchEnv(EnvBase):
    """A batched TorchRL env over ``robots`` (any backend's :class:`~hexapod_envs.backend.Robots`);
    made by :func:`make_env`, which the module docstring describes.

    Args:
        robots: the batch of robots (``robots.n`` is the batch size).
        max_cycles: steps per episode (then truncated).
        group_map: group name -> its legs (each leg in exactly one group); one group ``"legs"``
            of every leg by default.
        device: where the tensors are made.
    """

    def __init__(
        self,
        robots,
        max_cycles: int,
        *,
        group_map: Mapping[str, Sequence[str]] | None = None,
        device: str = "cpu",
    ) -> None:
        super().__init__(device=device, batch_size=torch.Size([robots.n]))
        self.robots = robots
        self.model = model = robots.model
        self.max_cycles = check.integer("max_cycles", max_cycles, 1)
        self.group_map = self._check_groups(group_map, model.morphology.names)
        self.rng = np.random.default_rng()
        names = model.morphology.names
        self._legs = {
            g: np.array([names.index(a) for a in agents]) for g, agents in self.group_map.items()
        }
        self._views = PaddedViews(model)
        legs = range(model.n_legs)
        self._roles = np.array([role_onehot(model, leg) for leg in legs], np.float32)  # [L, roles]
        self._obs_size = self._views.width * model.n_zones + len(ROLES)
        self._make_specs()

    @staticmethod
    def _check_groups(group_map, agents: Sequence[str]) -> dict[str, list[str]]:
        if group_map is None:
            return {GROUP: list(agents)}
        groups = check.mapping("group_map", group_map)
        listed = [a for members in groups.values() for a in members]
        if sorted(listed) != sorted(agents) or any(not m for m in groups.values()):
            raise ValueError(
                f"group_map: expected every leg of {list(agents)} in exactly one non-empty group, "
                f"got {group_map!r}"
            )
        return {g: list(members) for g, members in groups.items()}

    # -- specs -----------------------------------------------------------------------------------
    def _make_specs(self) -> None:
        n = self.batch_size
        observation, action, reward, done = {}, {}, {}, self._done_spec(n)
        for group, legs in self._legs.items():
            shape = (*n, len(legs))
            observation[group] = Composite(observation=self._observation_leaf(shape), shape=shape)
            action[group] = Composite(action=self._action_leaf(shape), shape=shape)
            reward[group] = Composite(
                reward=Unbounded(shape=(*shape, 1), dtype=torch.float32), shape=shape
            )
            done[group] = self._done_spec(shape, unit=(1,))
        info = Composite(
            odometer=Unbounded(shape=n, dtype=torch.float32),
            displacement=Unbounded(shape=n, dtype=torch.float32),
            fallen=Categorical(2, shape=n, dtype=torch.bool),
            shape=n,
        )
        state = self._state_leaf(n)
        self.observation_spec = Composite(**observation, state=state, info=info, shape=n)
        self.action_spec = Composite(action, shape=n)
        self.reward_spec = Composite(reward, shape=n)
        self.done_spec = Composite(done, shape=n)

    def _observation_leaf(self, shape: tuple[int, ...]):
        """The spec of a group's observations ``[*shape, D]``."""
        return Bounded(0.0, 1.0, shape=(*shape, self._obs_size), dtype=torch.float32)

    def _action_leaf(self, shape: tuple[int, ...]):
        """The spec of a group's actions ``[*shape]``: a basis behaviour per leg."""
        return Categorical(self.model.n_actions, shape=shape, dtype=torch.int64)

    def _state_leaf(self, n: torch.Size):
        """The spec of ``state``: the joint zones one-hot."""
        size = self.model.n_legs * self.model.n_zones
        return Bounded(0.0, 1.0, shape=(*n, size), dtype=torch.float32)

    @staticmethod
    def _done_spec(shape: Sequence[int], unit: tuple[int, ...] = (1,)) -> Composite:
        flags = {
            key: Categorical(2, shape=(*shape, *unit), dtype=torch.bool)
            for key in ("done", "terminated", "truncated")
        }
        return Composite(flags, shape=torch.Size(shape))

    # -- observations ----------------------------------------------------------------------------
    def observations(self) -> np.ndarray:
        """Return ``[num_envs, n_legs, D]`` float32: every leg's ``"padded"`` observation."""
        zones = self.robots.zones
        onehot = zones_onehot(self._views.seen(zones), self.model.n_zones)  # [N, L, K_max * Z]
        roles = np.broadcast_to(self._roles, (len(zones), *self._roles.shape))
        return np.concatenate([onehot.astype(np.float32), roles], axis=-1)

    def state(self) -> np.ndarray:
        """Return ``[num_envs, n_legs * n_zones]`` float32: the joint zones one-hot."""
        return zones_onehot(self.robots.zones, self.model.n_zones).astype(np.float32)

    def _out(self, reward, clicks, fallen, terminated, truncated) -> TensorDict:
        """The tensordict of a step or a reset: numpy arrays made once, shared as tensors."""
        n = len(reward)
        observations = self.observations()
        flags = {"done": terminated | truncated, "terminated": terminated, "truncated": truncated}
        info = {
            "odometer": self.robots.odometer.astype(np.float32),
            "displacement": clicks.astype(np.float32),
            "fallen": fallen,
        }
        out = {
            "state": torch.from_numpy(self.state()),
            "info": {key: torch.from_numpy(value) for key, value in info.items()},
            **{key: torch.from_numpy(flag[:, None]) for key, flag in flags.items()},
        }
        shared = reward.astype(np.float32)
        for group, legs in self._legs.items():
            shape = (n, len(legs), 1)
            group_out = {"observation": torch.from_numpy(observations[:, legs])}
            group_out["reward"] = torch.from_numpy(
                np.repeat(shared[:, None], len(legs), 1)[..., None]
            )
            for key, flag in flags.items():
                group_out[key] = torch.from_numpy(
                    np.broadcast_to(flag[:, None, None], shape).copy()
                )
            out[group] = TensorDict(group_out, batch_size=shape[:2])
        return TensorDict(out, batch_size=n, device=self.device)

    # -- EnvBase ---------------------------------------------------------------------------------
    def _set_seed(self, seed: int | None) -> None:
        self.rng = np.random.default_rng(seed)

    def _reset(self, tensordict: TensorDictBase | None = None, **kwargs: Any) -> TensorDictBase:
        mask = None
        if tensordict is not None:
            reset = tensordict.get("_reset", None)
            if reset is None:  # TorchRL may name the robots to reset per group only
                resets = [tensordict.get((g, "_reset"), None) for g in self._legs]
                resets = [r.reshape(len(r), -1).any(-1) for r in resets if r is not None]
                reset = torch.stack(resets).any(0) if resets else None
            if reset is not None:
                mask = reset.reshape(self.batch_size[0], -1).any(-1).cpu().numpy()
        self.robots.reset(self.rng, None, mask)
        n = self.batch_size[0]
        zeros, no = np.zeros(n), np.zeros(n, dtype=bool)
        out = self._out(zeros, zeros, no, no, no)
        for group in self._legs:
            del out[group, "reward"]
        return out

    def _leg_actions(self, tensordict: TensorDictBase, dtype: type, *per_leg: int) -> np.ndarray:
        """Every group's actions gathered into ``[num_envs, n_legs, *per_leg]`` of ``dtype``."""
        actions = np.empty((self.batch_size[0], self.model.n_legs, *per_leg), dtype=dtype)
        for group, legs in self._legs.items():
            actions[:, legs] = tensordict.get((group, "action")).cpu().numpy()
        return actions

    def _advance(self, tensordict: TensorDictBase) -> StepOutcome:
        """Step every robot by the basis behaviours of ``tensordict``'s actions."""
        actions = self._leg_actions(tensordict, np.int64)
        actions = check.index_array("action", actions, actions.shape, self.model.n_actions)
        return self.robots.step(actions, self.rng)

    def _step(self, tensordict: TensorDictBase) -> TensorDictBase:
        outcome = self._advance(tensordict)
        terminated = (
            outcome.fallen.copy()
            if self.model.config.terminate_on_fall
            else np.zeros(len(outcome.reward), bool)
        )
        truncated = self.robots.steps >= self.max_cycles
        return self._out(outcome.reward, outcome.clicks, outcome.fallen, terminated, truncated)


class ContinuousTorchEnv(HexapodTorchEnv):
    """A batched TorchRL env over the body's continuous face (``robots``:
    :data:`~hexapod_envs.physics.continuous.CONTINUOUS`'s); made by :func:`make_env`, which the
    module docstring describes.

    Args:
        robots: the batch of robots (``robots.n`` is the batch size).
        max_cycles: control periods per episode (then truncated).
        control_period: seconds each action is held, a multiple of the timestep; None: the
            decision period (as the continuous face's envs take it).
        group_map: as :class:`HexapodTorchEnv`'s.
        device: where the tensors are made.
    """

    def __init__(
        self,
        robots,
        max_cycles: int,
        control_period: float | None = None,
        *,
        group_map: Mapping[str, Sequence[str]] | None = None,
        device: str = "cpu",
    ) -> None:
        from hexapod_envs.physics.continuous import ContinuousBody

        self.body = ContinuousBody(robots, control_period)
        super().__init__(robots, max_cycles, group_map=group_map, device=device)

    def _observation_leaf(self, shape: tuple[int, ...]):
        size = self.body.width + len(ROLES)
        return Unbounded(shape=(*shape, size), dtype=torch.float32)

    def _action_leaf(self, shape: tuple[int, ...]):
        return Bounded(-1.0, 1.0, shape=(*shape, 2), dtype=torch.float32)

    def _state_leaf(self, n: torch.Size):
        return Unbounded(shape=(*n, self.body.state_size), dtype=torch.float32)

    def observations(self) -> np.ndarray:
        """Return ``[num_envs, n_legs, D]`` float32: every leg's continuous observation, padded
        with zeros to the widest leg's, then its role one-hot."""
        legs = self.body.leg_observations()
        roles = np.broadcast_to(self._roles, (len(legs), *self._roles.shape))
        return np.concatenate([legs, roles], axis=-1)

    def state(self) -> np.ndarray:
        """Return ``[num_envs, state size]`` float32: every joint's angle and velocity, then the
        torso's readings."""
        return self.body.states()

    def _advance(self, tensordict: TensorDictBase) -> StepOutcome:
        """Hold the servo targets of ``tensordict``'s actions for a control period."""
        return self.body.step(self._leg_actions(tensordict, np.float64, 2))


class NumericInfos(BaseParallelWrapper):
    """A PettingZoo parallel env whose infos keep only their numeric entries (TorchRL's
    ``PettingZooWrapper`` cannot store a string such as ``infos["zones"]``)."""

    def reset(self, seed: int | None = None, options: dict | None = None):
        observations, infos = self.env.reset(seed=seed, options=options)
        return observations, self._numeric(infos)

    def step(self, actions: dict):
        *rest, infos = self.env.step(actions)
        return (*rest, self._numeric(infos))

    @staticmethod
    def _numeric(infos: dict) -> dict:
        return {
            agent: {k: v for k, v in info.items() if isinstance(v, (bool, int, float, np.number))}
            for agent, info in infos.items()
        }
