"""The rows of ``hexapod throughput`` for the batched TorchRL env (:mod:`hexapod_envs.torchrl`,
the ``[marl]`` extra), each against a floor measured in the same run, on one torch thread:

- N = 100 robots of Kafka through ``make_env`` in robot-steps per second, against the package's
  own batch env (:class:`~hexapod_envs.vector.HexapodBatchEnv`, the same robots without TorchRL);
- the same against TorchRL's own floor: :class:`CachedStepEnv`, ``make_env``'s env whose every
  step returns one tensordict made once (no robots stepped, no observations made): what
  TorchRL's ``step_and_maybe_reset`` costs around any env of these specs;
- N = 10 robots through ``make_env``, against the plain route, TorchRL's ``PettingZooWrapper``
  over the PettingZoo parallel env (one robot per step).
"""

from __future__ import annotations

import numpy as np
import torch

from benchmarks.throughput.timing import BANK, Row, best_times
from hexapod_envs import kafka_v0
from hexapod_envs.presets import PRESETS
from hexapod_envs.torchrl import HexapodTorchEnv, NumericInfos, make_env
from hexapod_envs.vector import HexapodBatchEnv


def torchrl_steps(num_envs: int, seed: int):
    """Return ``run(n)``: ``n`` steps (with TorchRL's partial resets) of ``num_envs`` Kafka
    robots through :func:`~hexapod_envs.torchrl.make_env`, actions pre-drawn."""
    env = make_env("Kafka", num_envs=num_envs)
    env.set_seed(seed)
    return stepping(env, (num_envs, 6), seed)


def stepping(env, shape: tuple[int, ...], seed: int):
    """Return ``run(n)``: ``n`` steps of the TorchRL ``env`` (with its resets), the legs' actions
    of ``shape`` pre-drawn."""
    bank = torch.from_numpy(np.random.default_rng(seed).integers(0, 2, (BANK, *shape)))
    state = {"td": env.reset()}

    def run(n: int) -> None:
        td = state["td"]
        for t in range(n):
            td.set(("legs", "action"), bank[t % BANK])
            _, td = env.step_and_maybe_reset(td)
        state["td"] = td

    return run


class CachedStepEnv(HexapodTorchEnv):
    """A :class:`~hexapod_envs.torchrl.HexapodTorchEnv` whose every step returns (a clone of) its
    first step's tensordict: TorchRL's machinery around the env, without the env's work."""

    cached = None

    def _step(self, tensordict):
        if self.cached is None:
            self.cached = super()._step(tensordict)
        return self.cached.clone()


def cached_steps(num_envs: int, seed: int):
    """Return ``run(n)``: ``n`` steps of :class:`CachedStepEnv` over ``num_envs`` Kafka robots."""
    real = make_env("Kafka", num_envs=num_envs)
    env = CachedStepEnv(real.robots, real.max_cycles)
    env.set_seed(seed)
    return stepping(env, (num_envs, 6), seed)


def batch_env_steps(num_envs: int, seed: int):
    """Return ``run(n)``: ``n`` steps of ``num_envs`` Kafka robots through the package's batch
    env."""
    env = HexapodBatchEnv.from_preset("Kafka", num_envs)
    env.reset(seed=seed)
    bank = np.random.default_rng(seed).integers(0, 2, (BANK, num_envs, 6))

    def run(n: int) -> None:
        for t in range(n):
            env.step(bank[t % BANK])

    return run


def wrapper_steps(seed: int):
    """Return ``run(n)``: ``n`` steps of one Kafka robot through TorchRL's ``PettingZooWrapper``."""
    from torchrl.envs import PettingZooWrapper

    parallel = NumericInfos(kafka_v0.parallel_env())
    env = PettingZooWrapper(parallel, group_map={"legs": parallel.possible_agents})
    env.set_seed(seed)
    return stepping(env, (6,), seed)


def rows(quick: bool = False, seed: int = 0) -> list[Row]:
    """Measure the three rows (``quick``: shorter timings)."""
    repeats, steps = (2, 100) if quick else (5, 400)
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        runs = [torchrl_steps(100, seed), batch_env_steps(100, seed), cached_steps(100, seed)]
        big = best_times(runs, steps, repeats)
        small = best_times([torchrl_steps(10, seed), wrapper_steps(seed)], steps, repeats)
    finally:
        torch.set_num_threads(threads)
    rate, floor, cached = (100 * steps / t for t in big)
    small_rate, wrapper_rate = 10 * steps / small[0], steps / small[1]
    episode = PRESETS["Kafka"].max_cycles
    unit = "robot-steps/s"
    return [
        Row.against(
            f"TorchRL make_env, N=100 Kafka (resets by mask every {episode} steps), vs batch env",
            rate, unit, floor, 0.5, "the batch env",
        ),
        Row.against(
            "TorchRL make_env, N=100 Kafka, vs TorchRL around a cached step (its own floor)",
            rate, unit, cached, None, "reported: TorchRL's share of a step",
        ),
        Row.against(
            "TorchRL make_env, N=10 Kafka, vs PettingZooWrapper over the parallel env",
            small_rate, unit, wrapper_rate, 10, "the wrapper",
        ),
    ]  # fmt: skip
