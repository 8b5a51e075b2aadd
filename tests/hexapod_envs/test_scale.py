"""Every advertised size (``n_pairs`` 2 to 8, 3 and 4 zones, full and sparse coupling) builds and
steps, as the parallel and the batch env, in bounded memory (traced by tracemalloc, which counts
every numpy allocation and nothing from other processes)."""

from __future__ import annotations

import tracemalloc
from itertools import product

import numpy as np
import pytest

from hexapod_envs import parallel
from hexapod_envs.observations import observe
from hexapod_envs.parallel import HexapodParallelEnv
from hexapod_envs.vector import HexapodBatchEnv

MEMORY_BOUND = 64 * 2**20
"""Bytes an env may allocate, at its peak, while it is built and stepped (~10 MB are needed)."""


class TracedPeak:
    """The peak of traced allocations inside a ``with`` block, above what was held at its start."""

    def __enter__(self) -> TracedPeak:
        self.started = not tracemalloc.is_tracing()
        if self.started:
            tracemalloc.start()
        tracemalloc.reset_peak()
        self.base = tracemalloc.get_traced_memory()[0]
        return self

    def __exit__(self, *exc) -> None:
        self.peak = tracemalloc.get_traced_memory()[1] - self.base
        if self.started:
            tracemalloc.stop()


def step_parallel(options: dict, steps: int) -> HexapodParallelEnv:
    env = HexapodParallelEnv(max_cycles=steps, **options)
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    while env.agents:
        env.step({agent: int(rng.integers(env.model.n_actions)) for agent in env.agents})
    return env


def step_batch(options: dict, steps: int) -> HexapodBatchEnv:
    env = HexapodBatchEnv(num_envs=256, **options)
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    for _ in range(steps):
        observations, *_ = env.step(rng.integers(0, env.n_actions, size=(256, env.n_legs)))
    np.testing.assert_array_equal(observations, env.model.observe_index(env.zones))
    return env


@pytest.mark.parametrize("n_pairs", range(2, 9))
def test_every_size_builds_and_steps_in_bounded_memory(n_pairs):
    for zones, coupling, run in product((3, 4), ("full", "sparse"), (step_parallel, step_batch)):
        options = {"n_pairs": n_pairs, "zones": zones, "coupling": coupling, "init": "random"}
        with TracedPeak() as traced:
            env = run(options, 20)
        assert traced.peak < MEMORY_BOUND, (options, run.__name__, traced.peak)
        assert env.model.n_legs == 2 * n_pairs


def test_the_parallel_env_bounds_its_lookups(monkeypatch):
    """Past ``CACHED`` joint states the env forgets its oldest lookups, and observes as before."""
    monkeypatch.setattr(parallel, "CACHED", 16)
    env = HexapodParallelEnv(max_cycles=10**6, n_pairs=8, zones=4, init="random")
    env.reset(seed=0)
    rng = np.random.default_rng(1)
    names = env.possible_agents
    with TracedPeak():
        for _ in range(100):
            env.step(dict(zip(names, rng.integers(0, 2, size=16).tolist(), strict=True)))
        held = tracemalloc.get_traced_memory()[0]
        for _ in range(400):  # some 400 new joint states and action tuples: ~3 MB if all kept
            observations, *_ = env.step(
                dict(zip(names, rng.integers(0, 2, size=16).tolist(), strict=True))
            )
        grown = tracemalloc.get_traced_memory()[0] - held
    assert grown < 1 << 19, grown
    zones = env.state()[None]
    for i, name in enumerate(names):
        np.testing.assert_array_equal(
            observations[name], observe(env.model, zones, i, "multidiscrete")[0]
        )
