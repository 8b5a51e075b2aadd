"""Every API is a view of one model: the same seed and actions give the same trajectory in the
PettingZoo parallel env, the Gymnasium central env, the VectorEnv and the per-leg batch env."""

from __future__ import annotations

from typing import NamedTuple

import gymnasium as gym
import numpy as np
import pytest

import hexapod_envs  # noqa: F401  (registers the ids)
from hexapod_envs.parallel import HexapodParallelEnv
from hexapod_envs.vector import HexapodBatchEnv, HexapodVectorEnv

MAX_STEPS = 9
NOISY_CONFIGS = [
    {"p_fail": 0.2, "slip_std": 0.3, "terminate_on_fall": True},
    {"zones": 4, "coupling": "sparse", "p_fail": 0.1, "slip_std": 0.2, "odometer": "integer"},
    {
        "zones": 4,
        "basis": "goto",
        "p_fail": 0.3,
        "slip_std": 0.1,
        "faults": {"L2": "lifted", "R3": "stuck"},
        "terminate_on_fall": True,
        "fall_penalty": 0.25,
    },
    {"n_pairs": 4, "p_fail": 0.2, "slip_std": 0.2, "terminate_on_fall": True},  # not compiled
]
INFO_KEYS = ("odometer", "displacement", "fallen")
FRESH = (0.0, False, False)  # reward, terminated, truncated of a reset (or an autoreset step)


class Record(NamedTuple):
    """One API's output of a step or reset, in common terms."""

    zones: list[int]
    legs: list[int] | None  # each leg's index observation, where the API has them
    outcome: tuple[float, bool, bool]  # reward, terminated, truncated
    info: dict | None


def central_record(output) -> Record:
    obs, *outcome, info = output
    return Record(obs.tolist(), None, tuple(outcome) or FRESH, info)


def parallel_record(env: HexapodParallelEnv, output) -> Record:
    observations, *per_agent, infos = output
    legs = [int(observations[agent]) for agent in env.possible_agents]
    outcome = tuple(_common(values.values()) for values in per_agent) or FRESH
    info = _common(
        tuple((key, value) for key, value in info.items() if key != "zones")
        for info in infos.values()
    )
    assert {info["zones"] for info in infos.values()} == {
        env.model.discretization.format(env.state())
    }
    return Record(env.state().tolist(), legs, outcome, dict(info))


def vector_record(output, robot: int = 0) -> Record:
    obs, *outcome, infos = output
    info = {key: infos[key][robot].item() for key in INFO_KEYS}
    return Record(obs[robot].tolist(), None, tuple(x[robot].item() for x in outcome) or FRESH, info)


def batch_record(env: HexapodBatchEnv, output, robot: int = 0) -> Record:
    obs, *outcome, infos = output
    info = {key: infos[key][robot].item() for key in INFO_KEYS}
    outcome = tuple(x[robot].item() for x in outcome) or FRESH
    return Record(env.zones[robot].tolist(), obs[robot].tolist(), outcome, info)


def _common(values):
    values = list(values)
    assert all(value == values[0] for value in values), values
    return values[0]


def assert_same(*records: Record) -> None:
    for field in Record._fields:
        _common(getattr(r, field) for r in records if getattr(r, field) is not None)


class OneRobot:
    """The central, parallel, vector and batch envs over one robot, stepped together."""

    def __init__(self, **options) -> None:
        self.central = gym.make(
            "hexapod_envs/HexapodGaitCentral-v0", max_episode_steps=MAX_STEPS, **options
        )
        self.parallel = HexapodParallelEnv(max_cycles=MAX_STEPS, obs_type="index", **options)
        self.vector = HexapodVectorEnv(num_envs=1, max_episode_steps=MAX_STEPS, **options)
        self.batch = HexapodBatchEnv(num_envs=1, max_episode_steps=MAX_STEPS, **options)
        self.model = self.batch.model
        self.ended = False

    def reset(self, seed: int) -> None:
        assert_same(
            central_record(self.central.reset(seed=seed)),
            parallel_record(self.parallel, self.parallel.reset(seed=seed)),
            vector_record(self.vector.reset(seed=seed)),
            batch_record(self.batch, self.batch.reset(seed=seed)),
        )
        self.ended = False

    def step(self, joint_action: int) -> Record:
        """One step. After an episode's end the batched envs autoreset (ignoring the action) and
        the central and parallel envs are reset by hand, without a seed."""
        legs = self.model.decode_action(np.array([joint_action]))
        if self.ended:
            central = central_record(self.central.reset())
            parallel = parallel_record(self.parallel, self.parallel.reset())
        else:
            central = central_record(self.central.step(joint_action))
            actions = dict(zip(self.parallel.agents, legs[0].tolist(), strict=True))
            parallel = parallel_record(self.parallel, self.parallel.step(actions))
        vector = vector_record(self.vector.step(np.array([joint_action])))
        batch = batch_record(self.batch, self.batch.step(legs))
        assert_same(central, parallel, vector, batch)
        self.ended = central.outcome[1] or central.outcome[2]
        return central


@pytest.mark.parametrize("options", NOISY_CONFIGS)
def test_one_robot_follows_the_same_trajectory_in_every_api(options):
    robot = OneRobot(**options)
    robot.reset(seed=21)
    rng = np.random.default_rng(0)
    records = [robot.step(int(rng.integers(robot.model.n_joint_actions))) for _ in range(400)]
    ends = sum(r.outcome[1] or r.outcome[2] for r in records)
    falls = sum(r.info["fallen"] for r in records)
    assert ends >= 20 and falls > 0  # many episodes, falls, noise and autoresets


def test_reseeding_restarts_the_same_trajectory_in_every_api():
    robot = OneRobot(p_fail=0.2, slip_std=0.3, init="random")
    runs = []
    for _ in range(2):
        robot.reset(seed=5)
        rng = np.random.default_rng(1)
        runs.append([robot.step(int(rng.integers(robot.model.n_joint_actions))) for _ in range(30)])
    assert runs[0] == runs[1]


@pytest.mark.parametrize(
    "options",
    [{"terminate_on_fall": True}, {"zones": 4, "coupling": "sparse", "basis": "goto"}],
)
def test_each_robot_of_a_noiseless_batch_is_a_separate_env(options):
    """p_fail = 0: robot i of a batch is a central and a parallel env started where it starts."""
    n = 8
    batch = HexapodBatchEnv(num_envs=n, max_episode_steps=MAX_STEPS, **options)
    centrals = [
        gym.make("hexapod_envs/HexapodGaitCentral-v0", max_episode_steps=MAX_STEPS, **options)
        for _ in range(n)
    ]
    parallels = [
        HexapodParallelEnv(max_cycles=MAX_STEPS, obs_type="index", **options) for _ in range(n)
    ]

    def start_twins(i: int, record: Record) -> None:
        start = {"init": batch.zones[i]}
        assert_same(
            record,
            central_record(centrals[i].reset(options=start)),
            parallel_record(parallels[i], parallels[i].reset(options=start)),
        )

    output = batch.reset(seed=3)
    for i in range(n):
        start_twins(i, batch_record(batch, output, i))
    autoreset = np.zeros(n, dtype=bool)  # the robots this step autoresets
    ends = 0
    rng = np.random.default_rng(3)
    for _ in range(150):
        actions = rng.integers(0, batch.n_actions, size=(n, batch.n_legs))
        output = batch.step(actions)
        for i in range(n):
            if autoreset[i]:
                start_twins(i, batch_record(batch, output, i))
                continue
            joint = int(batch.model.encode_action(actions[i]))
            legs = dict(zip(parallels[i].agents, actions[i].tolist(), strict=True))
            assert_same(
                batch_record(batch, output, i),
                central_record(centrals[i].step(joint)),
                parallel_record(parallels[i], parallels[i].step(legs)),
            )
        autoreset = output[2] | output[3]
        ends += int(autoreset.sum())
    assert ends > 2 * n  # many episodes of each robot, so many autoresets
