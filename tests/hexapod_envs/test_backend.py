"""The backend seam: every env adapter steps the robots of its class's ``backend``, so another body
(options of its own, options it refuses, its own pictures) is the same envs over other robots."""

from __future__ import annotations

import warnings

import numpy as np
import pettingzoo.test as pzt
import pytest
from checkers import DESIGNED_ADVICE
from pettingzoo.utils import parallel_to_aec

from hexapod_envs import HexapodConfig, HexapodModel
from hexapod_envs.backend import KINEMATIC, Backend
from hexapod_envs.central import HexapodCentralEnv
from hexapod_envs.parallel import HexapodParallelEnv
from hexapod_envs.simulator import RobotBatch
from hexapod_envs.vector import HexapodBatchEnv, HexapodVectorEnv

FRAME = np.full((4, 5, 3), 7, dtype=np.uint8)


class CountingRobots:
    """Robots with :class:`RobotBatch`'s interface that walk twice as far on a ``belt_ratio`` of
    2 (an option of this backend only) and count their steps: not a RobotBatch, only like one."""

    def __init__(self, options: dict, n: int) -> None:
        self.belt_ratio = options.pop("belt_ratio", 1.0)
        self._robots = RobotBatch(HexapodModel(HexapodConfig.from_options(options)), n)
        self.model, self.n = self._robots.model, n
        self.calls = 0

    state = property(lambda self: self._robots.state)
    odometer = property(lambda self: self._robots.odometer)
    steps = property(lambda self: self._robots.steps)
    zones = property(lambda self: self._robots.zones)

    def reset(self, rng, init=None, mask=None):
        self._robots.reset(rng, init, mask)

    def _counted(self, outcome):
        self.calls += 1
        outcome.reward *= self.belt_ratio
        return outcome

    def step(self, actions, rng):
        return self._counted(self._robots.step(actions, rng))

    def step_joint(self, joint_actions, rng):
        return self._counted(self._robots.step_joint(joint_actions, rng))

    def step_one(self, joint_action, rng):
        outcome = self.step_joint(np.array([joint_action]), rng)
        return float(outcome.reward[0]), float(outcome.clicks[0]), bool(outcome.fallen[0])

    def observe_index(self):
        return self._robots.observe_index()


COUNTING = Backend(
    "counting",
    CountingRobots,
    picture=lambda robots: lambda zones, odometer, fallen: FRAME.copy(),
    refused={"slip_std": "its belt does not slip"},
)


class CountingParallelEnv(HexapodParallelEnv):
    backend = COUNTING


class CountingCentralEnv(HexapodCentralEnv):
    backend = COUNTING


class CountingVectorEnv(HexapodVectorEnv):
    backend = COUNTING


class CountingBatchEnv(HexapodBatchEnv):
    backend = COUNTING


MAKERS = {
    "parallel": CountingParallelEnv,
    "central": CountingCentralEnv,
    "vector": lambda **kw: CountingVectorEnv(num_envs=3, **kw),
    "batch": lambda **kw: CountingBatchEnv(num_envs=3, **kw),
}


@pytest.mark.parametrize("make", MAKERS.values(), ids=MAKERS.keys())
def test_every_env_steps_its_backends_robots_with_its_options(make):
    env = make(belt_ratio=2.0, init="BCBCBC")
    robots = env.robots
    assert isinstance(robots, CountingRobots) and robots.belt_ratio == 2.0
    env.reset(seed=0)
    tripod = env.model.encode_action(np.array([1, 1, 1, 0, 0, 0]))  # BCBCBC -> CACBCB: 12 clicks
    if isinstance(env, HexapodParallelEnv):
        _, rewards, *_ = env.step(dict(zip(env.agents, [1, 1, 1, 0, 0, 0], strict=True)))
        reward = rewards["L1"]
    elif isinstance(env, HexapodBatchEnv):
        reward = env.step(np.tile([1, 1, 1, 0, 0, 0], (3, 1)))[1][0]
    elif isinstance(env, HexapodVectorEnv):
        reward = env.step(np.full(3, tripod))[1][0]
    else:
        reward = env.step(int(tripod))[1]
    plain = HexapodModel(HexapodConfig(init="BCBCBC"))
    start = plain.encode_state(plain.init)
    assert robots.calls == 1 and reward == 2 * plain.tables.clicks[start, tripod] != 0


@pytest.mark.parametrize("make", MAKERS.values(), ids=MAKERS.keys())
def test_a_backend_refuses_the_options_that_mean_nothing_to_it(make):
    with pytest.raises(ValueError, match=r"^slip_std: means nothing for the counting robots"):
        make(slip_std=0.1)


@pytest.mark.parametrize("env_class", [HexapodParallelEnv, HexapodCentralEnv, HexapodBatchEnv])
def test_a_backends_own_options_are_unknown_to_the_others(env_class):
    with pytest.raises(ValueError, match=r"unknown option\(s\) \['belt_ratio'\]"):
        env_class(belt_ratio=2.0)


def test_another_backends_envs_pass_the_checkers_and_draw_its_pictures():
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        pzt.parallel_api_test(CountingParallelEnv(p_fail=0.1), num_cycles=1000)
        pzt.api_test(parallel_to_aec(CountingParallelEnv()), num_cycles=1000)
    assert {str(w.message) for w in caught} <= DESIGNED_ADVICE
    for env_class in (CountingParallelEnv, CountingCentralEnv):
        env = env_class(render_mode="rgb_array")
        env.reset(seed=0)
        np.testing.assert_array_equal(env.render(), FRAME)
    text = CountingParallelEnv(render_mode="ansi", init="BCBCBC")
    text.reset(seed=0)
    assert text.render().splitlines()[0] == "L1 B"


def test_the_kinematic_backend_is_every_envs_default():
    for env_class in (HexapodParallelEnv, HexapodCentralEnv, HexapodVectorEnv, HexapodBatchEnv):
        assert env_class.backend is KINEMATIC
    assert isinstance(KINEMATIC.robots({"zones": 4}, 2), RobotBatch)
