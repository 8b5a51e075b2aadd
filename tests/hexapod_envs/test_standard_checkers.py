"""The standard checkers on every registered env, kinematic and physics, and every ``obs_type``,
called exactly as their docs call them: every test of ``pettingzoo.test`` and Gymnasium's
``check_env``."""

import importlib
import warnings
from functools import partial

import gymnasium as gym
import pettingzoo
import pettingzoo.test as pzt
import pytest
from checkers import DESIGNED_ADVICE, PROBE_ADVICE, pettingzoo_checkers_advice
from gymnasium.utils.env_checker import check_env

import hexapod_envs  # noqa: F401  (registers the envs)
from hexapod_envs.config import OBS_TYPES
from hexapod_envs.registration import PETTINGZOO_MODULES, PHYSICS_MODULES

PRESETS = {**PETTINGZOO_MODULES, **{f"{p}Physics": m for p, m in PHYSICS_MODULES.items()}}
CASES = [
    pytest.param(f"hexapod_envs/{name}-v0", obs_type, id=f"{name}-{obs_type}")
    for name in PRESETS
    for obs_type in OBS_TYPES
]


@pytest.mark.parametrize(("env_id", "obs_type"), CASES)
def test_every_pettingzoo_test_on_every_registered_env(env_id, obs_type):
    make_parallel = partial(pettingzoo.make, "parallel", env_id, obs_type=obs_type)
    make_aec = partial(pettingzoo.make, "aec", env_id, obs_type=obs_type)
    # the top view (or MuJoCo's picture) is drawn alike for every obs_type: once per body is enough
    advice = pettingzoo_checkers_advice(make_parallel, make_aec, render=obs_type == "index")
    assert PROBE_ADVICE in advice and advice <= DESIGNED_ADVICE


@pytest.mark.parametrize("module", PRESETS.values())
def test_max_cycles_test_on_every_env_module(module):
    pzt.max_cycles_test(importlib.import_module(module))


@pytest.mark.parametrize(
    ("env_id", "obs_type"),
    [
        pytest.param(f"hexapod_envs/{name}Central-v0", obs_type, id=f"{name}-{obs_type}")
        for name in PRESETS
        for obs_type in OBS_TYPES
    ],
)
def test_gymnasium_check_env_on_every_registered_env(env_id, obs_type):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(gym.make(env_id, obs_type=obs_type).unwrapped)
