"""Throughput rows of the kinematic package: the envs, the batched learners, the GA and the
compiled tables, each against a floor measured in the same run where one exists.

- the PettingZoo parallel env (Kafka, random valid actions, infos on) against a do-nothing
  ``ParallelEnv`` with the same agents and spaces that returns fresh dicts of the same shape (the
  dict-API floor), and what ``pettingzoo.test.performance_benchmark`` says of the AEC twin;
- the per-leg batch env (N = 4096 robots, 3 zones, full coupling, ``p_fail = 0.1``, per-leg
  observations produced) in robot-steps per second, against a bare numpy gather
  ``next_state[s, a]`` of the same N (the memory floor);
- tabular learners batched across seeds: the paper's experiment (300 episodes x 10 steps on Kafka)
  for 1000 seeds of ``cooperative_q`` in one call, and one seed alone;
- the GA's fitness of a whole population over all 4096 initial states, per controller;
- the compiled tables' memory, and which variants are too large to compile.
"""

from __future__ import annotations

import contextlib
import io
import re
from collections.abc import Callable

import numpy as np
from pettingzoo import ParallelEnv

from benchmarks.throughput.timing import BANK, Row, best_time, best_times, parallel_steps
from hexapod_envs import HexapodConfig, HexapodModel, cruse_v0, kafka_v0
from hexapod_envs.vector import HexapodBatchEnv


class DictFloorEnv(ParallelEnv):
    """A ``ParallelEnv`` that does nothing but return fresh dicts shaped like the hexapod's: the
    cost of the dict API itself, which no environment with this interface can go below."""

    metadata = {"name": "dict_floor_v0"}  # noqa: RUF012 (PettingZoo's convention)

    def __init__(self, like: ParallelEnv, max_cycles: int) -> None:
        self.possible_agents = list(like.possible_agents)
        self.agents: list[str] = []
        self._spaces = {
            a: (like.observation_space(a), like.action_space(a)) for a in self.possible_agents
        }
        self._observation = like.observation_space(like.possible_agents[0]).sample()
        self.max_cycles, self._t = max_cycles, 0

    def observation_space(self, agent: str):
        return self._spaces[agent][0]

    def action_space(self, agent: str):
        return self._spaces[agent][1]

    def _observe(self) -> tuple[dict, dict]:
        observations = {a: self._observation.copy() for a in self.agents}
        info = {"odometer": 0.0, "displacement": 0.0, "fallen": False, "zones": ""}
        return observations, {a: dict(info) for a in self.agents}

    def reset(self, seed=None, options=None):
        self.agents, self._t = self.possible_agents[:], 0
        return self._observe()

    def step(self, actions):
        self._t += 1
        done = self._t >= self.max_cycles
        observations, infos = self._observe()
        rewards = dict.fromkeys(self.agents, 0.0)
        terminations = dict.fromkeys(self.agents, False)
        truncations = dict.fromkeys(self.agents, done)
        if done:
            self.agents = []
        return observations, rewards, terminations, truncations, infos


def _parallel_steps(env: ParallelEnv, seed: int) -> Callable[[int], None]:
    """:func:`parallel_steps` of :data:`BANK` random actions drawn from ``seed``."""
    rng = np.random.default_rng(seed)
    bank = [{a: int(rng.integers(2)) for a in env.possible_agents} for _ in range(BANK)]
    return parallel_steps(env, bank, seed)


def parallel_env_rows(steps: int, repeats: int, seed: int) -> list[Row]:
    env = kafka_v0.parallel_env()
    floor_env = DictFloorEnv(env, env.max_cycles)
    env_time, floor_time = best_times(
        [_parallel_steps(env, seed), _parallel_steps(floor_env, seed)], steps, repeats
    )
    rate, floor = steps / env_time, steps / floor_time
    return [
        Row.against(
            "parallel env, Kafka, random actions", rate, "steps/s", floor, 0.5, "the dict-API floor"
        ),
    ]


def performance_benchmark_row() -> Row:
    """PettingZoo's own benchmark on the AEC twin (it runs for 5 s and prints its rates)."""
    import pettingzoo.test as pzt

    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        pzt.performance_benchmark(kafka_v0.env())
    turns = float(re.search(r"([\d.e+]+) turns per second", out.getvalue()).group(1))
    return Row(
        "pettingzoo performance_benchmark (AEC)",
        turns,
        "agent turns/s",
        None,
        None,
        "reported",
        True,
    )


def batch_env_rows(num_envs: int, steps: int, repeats: int, seed: int) -> list[Row]:
    env = HexapodBatchEnv(num_envs, max_episode_steps=100, zones=3, coupling="full", p_fail=0.1)
    rng = np.random.default_rng(seed)
    bank = rng.integers(0, env.n_actions, size=(BANK, num_envs, env.n_legs))
    env.reset(seed=seed)

    def run_batch(n: int) -> None:
        for t in range(n):
            env.step(bank[t % BANK])

    next_state = env.model.tables.next_state
    joint = rng.integers(0, env.model.n_joint_actions, size=(BANK, num_envs))
    state = rng.integers(0, env.model.n_states, size=num_envs)

    def run_gather(n: int) -> None:
        nonlocal state
        for t in range(n):
            state = next_state[state, joint[t % BANK]]

    batch_time, gather_time = best_times([run_batch, run_gather], steps, repeats)
    rate, floor = num_envs * steps / batch_time, num_envs * steps / gather_time
    label = f"batch env, N={num_envs}, 3 zones full, p_fail=0.1"
    return [
        Row(label, rate, "robot-steps/s", None, None, ">= 1e7 robot-steps/s", rate >= 1e7),
        Row.against(
            f"{label}, vs gather",
            rate,
            "robot-steps/s",
            floor,
            None,
            "reported (the memory floor of one table gather per robot)",
        ),
    ]


def batched_learner_rows(n_seeds: int, repeats: int) -> list[Row]:
    from agents.batched import learn_seeds

    def paper(seeds: range) -> Callable[[int], None]:
        return lambda _: learn_seeds("cooperative_q", "Kafka", seeds, steps=3000, share="roles")

    many = best_time(paper(range(n_seeds)), 1, repeats)
    one = best_time(paper(range(1)), 1, repeats)
    return [
        Row(
            f"cooperative_q, paper's experiment, {n_seeds} seeds batched",
            many,
            "s",
            None,
            None,
            "<= 5 s for 1000 seeds",
            many <= 5.0 * n_seeds / 1000,
        ),
        Row(
            "cooperative_q, paper's experiment, 1 seed",
            one,
            "s",
            None,
            None,
            "<= 0.5 s",
            one <= 0.5,
        ),
    ]


def ga_fitness_row(population: int, repeats: int, seed: int) -> Row:
    from agents.ga import GeneticAlgorithm

    ga = GeneticAlgorithm(cruse_v0.parallel_env(), seed=seed)
    genomes = np.random.default_rng(seed).integers(0, 2, size=(population, ga.n_genes))
    per = best_time(lambda _: ga.fitness(genomes), 1, repeats) / population
    return Row(
        f"GA fitness, population {population} x 4096 starts",
        per * 1e3,
        "ms/controller",
        None,
        None,
        "<= 2 ms",
        per <= 2e-3,
    )


def memory_rows() -> list[Row]:
    rows = []
    for zones, limit in ((3, 512 * 1024), (4, 2 * 1024 * 1024)):
        model = HexapodModel(HexapodConfig(zones=zones))
        kib = model.tables.nbytes / 1024
        rows.append(
            Row(
                f"compiled tables, {zones} zones",
                kib,
                "KiB",
                None,
                None,
                f"< {limit // 1024} KiB",
                kib * 1024 < limit,
            )
        )
    for options in ({"zones": 4, "basis": "goto"}, {"n_pairs": 4}):
        model = HexapodModel(HexapodConfig(**options))
        described = ", ".join(f"{k}={v}" for k, v in options.items())
        entries = model.n_states * model.n_joint_actions
        rows.append(
            Row(
                f"{described}: too large to compile, steps on the vectorised core",
                entries,
                "table entries",
                None,
                None,
                "not compiled",
                not model.compilable,
            )
        )
    return rows
