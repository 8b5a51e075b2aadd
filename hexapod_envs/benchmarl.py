"""BenchMARL tasks of the hexapod, with their configuration in code (no yaml inside site-packages).

:class:`HexapodTask` enumerates ``KAFKA``, ``CRUSE``, ``KAFKA_PHYSICS`` and ``CRUSE_PHYSICS``
(discrete actions: a basis behaviour per leg), and ``KAFKA_PHYSICS_CONTINUOUS`` and
``CRUSE_PHYSICS_CONTINUOUS`` (the body's continuous face: each leg's two servo targets);
``HexapodTask.KAFKA.get_task()`` is a :class:`HexapodTaskClass` (importable, so that BenchMARL can
pickle it into ``config.pkl``) whose env is :func:`hexapod_envs.torchrl.make_env` with
``num_envs`` robots: one group ``"legs"``, float observations and a float ``state`` (for QMIX,
VDN and MAPPO's and MASAC's critics). ``get_task(config={...})`` overrides the options
(``max_cycles``, ``p_fail``, ``control_period``...). Run an algorithm and score its greedy policy
against the dynamic-programming optimum of the kinematic model::

    python -m hexapod_envs.benchmarl --algorithm vdn --frames 100000 [--task kafka] [--seed 0]
    python -m hexapod_envs.benchmarl --algorithm masac --task kafka_physics_continuous

Needs the ``[marl]`` extra.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from collections.abc import Callable
from typing import Any

import torch
from benchmarl.algorithms import IppoConfig, MappoConfig, MasacConfig, QmixConfig, VdnConfig
from benchmarl.environments.common import Task, TaskClass
from benchmarl.experiment import Experiment, ExperimentConfig
from benchmarl.experiment.callback import Callback
from benchmarl.models.mlp import MlpConfig
from torchrl.data import Composite
from torchrl.envs import EnvBase
from torchrl.envs.utils import ExplorationType, set_exploration_type

from hexapod_envs import validation as check
from hexapod_envs.analysis import best_return
from hexapod_envs.torchrl import GROUP, HexapodTorchEnv, make_env, resolve_env

TASK_ENVS = {
    "KAFKA": "Kafka",
    "CRUSE": "Cruse",
    "KAFKA_PHYSICS": "KafkaPhysics",
    "CRUSE_PHYSICS": "CrusePhysics",
    "KAFKA_PHYSICS_CONTINUOUS": "KafkaPhysicsContinuous",
    "CRUSE_PHYSICS_CONTINUOUS": "CrusePhysicsContinuous",
}
"""Task name -> the env :func:`~hexapod_envs.torchrl.make_env` makes."""
ALGORITHMS = {
    "vdn": VdnConfig,
    "qmix": QmixConfig,
    "ippo": IppoConfig,
    "mappo": MappoConfig,
    "masac": MasacConfig,
}
"""The algorithms the command runs, by name (VDN and QMIX on the discrete tasks only)."""
GAMMA = 0.9
"""The discount of the runs (Kafka's episodes are 10 steps)."""


class HexapodTaskClass(TaskClass):
    """A hexapod task: ``config`` is ``{"env": <make_env's env>, **its options}``."""

    def get_env_fun(
        self, num_envs: int, continuous_actions: bool, seed: int | None, device
    ) -> Callable[[], EnvBase]:
        options = dict(self.config)
        env = options.pop("env")

        def make() -> HexapodTorchEnv:
            made = make_env(env, num_envs=num_envs, device=device, **options)
            made.set_seed(seed)
            return made

        return make

    @property
    def continuous(self) -> bool:
        """Whether the task is the body's continuous face (its actions servo targets)."""
        return resolve_env(self.config["env"])[2]

    def supports_continuous_actions(self) -> bool:
        return self.continuous

    def supports_discrete_actions(self) -> bool:
        return not self.continuous

    def max_steps(self, env: EnvBase) -> int:
        return env.max_cycles

    def has_render(self, env: EnvBase) -> bool:
        return False

    def group_map(self, env: EnvBase) -> dict[str, list[str]]:
        return env.group_map

    def observation_spec(self, env: EnvBase) -> Composite:
        spec = env.full_observation_spec_unbatched.clone()
        del spec["state"], spec["info"]
        return spec

    def info_spec(self, env: EnvBase) -> Composite | None:
        return None

    def state_spec(self, env: EnvBase) -> Composite | None:
        return Composite(state=env.full_observation_spec_unbatched["state"].clone())

    def action_spec(self, env: EnvBase) -> Composite:
        return env.full_action_spec_unbatched.clone()

    def action_mask_spec(self, env: EnvBase) -> Composite | None:
        return None

    @staticmethod
    def env_name() -> str:
        return "hexapod"


class HexapodTask(Task):
    """The hexapod's tasks; :meth:`get_task` needs no yaml (the config is :data:`TASK_ENVS`'s)."""

    KAFKA = None
    CRUSE = None
    KAFKA_PHYSICS = None
    CRUSE_PHYSICS = None
    KAFKA_PHYSICS_CONTINUOUS = None
    CRUSE_PHYSICS_CONTINUOUS = None

    @staticmethod
    def associated_class() -> type[TaskClass]:
        return HexapodTaskClass

    def get_task(self, config: dict[str, Any] | None = None) -> HexapodTaskClass:
        """Return the task, its env's options overridden by ``config``."""
        return HexapodTaskClass(self.name, {"env": TASK_ENVS[self.name], **(config or {})})


def experiment(
    algorithm: str,
    task: HexapodTaskClass,
    frames: int,
    seed: int,
    folder: str,
    n_envs: int = 10,
    callbacks: list[Callback] | None = None,
    **overrides: Any,
) -> Experiment:
    """Return a BenchMARL experiment of ``algorithm`` on ``task`` for ``frames`` frames (``n_envs``
    robots, a shared 64-64 MLP, gamma 0.9, batches of 1000 frames and 100 optimiser steps per batch
    off-policy), logging nothing, saving into ``folder``, with ``callbacks`` (picklable);
    ``overrides`` set other ``ExperimentConfig`` fields."""
    check.choice("algorithm", algorithm, ALGORITHMS)
    config = ExperimentConfig.get_from_yaml()
    config.max_n_frames = check.integer("frames", frames, 1)
    config.gamma = GAMMA
    config.lr = 3e-4
    batch = max(1, min(frames, 1000))
    config.on_policy_collected_frames_per_batch = batch
    config.off_policy_collected_frames_per_batch = batch
    config.on_policy_n_envs_per_worker = config.off_policy_n_envs_per_worker = n_envs
    config.on_policy_minibatch_size = min(config.on_policy_minibatch_size, batch)
    config.on_policy_n_minibatch_iters = 10
    config.off_policy_n_optimizer_steps = max(1, batch // 10)
    config.off_policy_train_batch_size = min(128, batch)
    config.off_policy_memory_size = 100_000
    config.exploration_anneal_frames = max(1, frames // 2)
    config.evaluation = config.render = config.create_json = False
    config.loggers = []
    config.checkpoint_at_end = False
    config.save_folder = folder
    for key, value in overrides.items():
        if not hasattr(config, key):
            raise ValueError(f"{key}: not an ExperimentConfig field")
        setattr(config, key, value)
    model = MlpConfig(
        num_cells=[64, 64], activation_class=torch.nn.Tanh, layer_class=torch.nn.Linear
    )
    algorithm_config = ALGORITHMS[algorithm].get_from_yaml()
    return Experiment(
        task, algorithm_config, model, seed, config, critic_model_config=model, callbacks=callbacks
    )


def greedy_return(run: Experiment, task: HexapodTaskClass, episodes: int = 16) -> float:
    """Return the mean return of ``run``'s deterministic policy over ``episodes`` robots'
    episodes."""
    env = task.get_env_fun(episodes, False, 12345, "cpu")()
    with torch.no_grad(), set_exploration_type(ExplorationType.DETERMINISTIC):
        rollout = env.rollout(env.max_cycles, policy=run.policy, break_when_any_done=False)
    return float(rollout["next", GROUP, "reward"][..., 0, 0].sum(-1).mean())


class GreedyCurve(Callback):
    """Records ``(frames, greedy_return)`` of the experiment after every training iteration
    (:func:`greedy_return` on ``task``): the learning curve of its deterministic policy."""

    def __init__(self, task: HexapodTaskClass) -> None:
        super().__init__()
        self.task = task
        self.frames: list[int] = []
        self.returns: list[float] = []

    def on_train_end(self, training_td, group: str) -> None:
        self.frames.append(int(self.experiment.total_frames))
        self.returns.append(greedy_return(self.experiment, self.task))


def optimum(task: HexapodTaskClass) -> float:
    """Return the kinematic model's best expected return of an episode of ``task`` (the physics
    body's reference too)."""
    env = task.get_env_fun(1, False, 0, "cpu")()
    return best_return(env.model, env.model.config.init, env.max_cycles)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--algorithm", choices=sorted(ALGORITHMS), default="vdn")
    parser.add_argument("--task", choices=[t.lower() for t in TASK_ENVS], default="kafka")
    parser.add_argument("--frames", type=int, default=100_000, help="frames to learn from")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    task = HexapodTask[args.task.upper()].get_task()
    torch.set_num_threads(1)  # small MLPs: one thread is fastest (FIELD-NOTES)
    try:
        with tempfile.TemporaryDirectory() as folder:
            run = experiment(args.algorithm, task, args.frames, args.seed, folder)
            run.run()
            score = greedy_return(run, task)
    except ValueError as error:
        print(f"hexapod_envs.benchmarl: {error}", file=sys.stderr)
        return 2
    print(
        f"{args.algorithm} on {args.task}: greedy_return: {score:.1f} optimum: {optimum(task):.1f}"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
