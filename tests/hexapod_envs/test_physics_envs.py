"""The env faces of the MuJoCo body (hexapod_envs/physics/envs.py): registered on import without
mujoco; the PettingZoo, Gymnasium and SB3 checkers; determinism over many steps; the options
split, checked and refused; divergence as an error; kinematic controllers loading and walking;
rendering. Physics steps take ~2 ms: episodes here are short."""

from __future__ import annotations

import inspect
import re
import warnings
from dataclasses import fields

import gymnasium as gym
import numpy as np
import pettingzoo
import pettingzoo.test as pzt
import pytest
from checkers import DESIGNED_ADVICE, pettingzoo_checkers_advice
from fresh_python import run_python
from gymnasium.utils.env_checker import check_env, data_equivalence
from PIL import Image
from stable_baselines3.common.env_checker import check_env as sb3_check_env

from agents import LEARNERS
from agents.controller import LookupTableController, tripod_controller
from benchmarks.cli import main as hexapod
from hexapod_envs import (
    HexapodConfig,
    cruse_physics_v0,
    cruse_v0,
    hexapod_gait_physics_v0,
    kafka_physics_v0,
    kafka_v0,
)
from hexapod_envs.field_docs import field_docs
from hexapod_envs.physics import PhysicsDivergence, PhysicsParams
from hexapod_envs.physics.backend import BODY_OPTIONS, REFUSED, ROBOT_OPTIONS
from hexapod_envs.physics.envs import (
    PhysicsBatchEnv,
    PhysicsCentralEnv,
    PhysicsParallelEnv,
    PhysicsVectorEnv,
)
from hexapod_envs.presets import PRESETS
from hexapod_envs.registration import PHYSICS_MODULES, pettingzoo_id

MODULES = [kafka_physics_v0, cruse_physics_v0, hexapod_gait_physics_v0]
VARIANTS = [
    {"n_pairs": 2, "basis": "goto", "obs_type": "index", "rig": "ground", "init": "random"},
    {
        "zones": 4,
        "coupling": "sparse",
        "obs_type": "onehot",
        "p_fail": 0.2,
        "faults": {"L2": "stuck", "R1": "lifted"},
        "terminate_on_fall": True,
        "odometer": "integer",
        "reset_noise_scale": 0.02,
        "friction": 0.8,
    },
]
STIFF = {"swing_kp": 1e4, "swing_damping": 0.0, "armature": 0.0, "swing_timeconst": 0.0}
"""Servos that blow the light legs up while the body settles."""
FACES = {
    "parallel": PhysicsParallelEnv,
    "central": PhysicsCentralEnv,
    "vector": lambda **kw: PhysicsVectorEnv(num_envs=2, **kw),
    "batch": lambda **kw: PhysicsBatchEnv(num_envs=2, **kw),
}


# -- registration ----------------------------------------------------------------------------------
def test_import_registers_every_physics_id_without_importing_mujoco():
    done = run_python(
        """
        import sys
        import gymnasium, pettingzoo
        import hexapod_envs
        assert "mujoco" not in sys.modules and "hexapod_envs.physics" not in sys.modules
        for preset in hexapod_envs.PRESETS:
            assert f"hexapod_envs/{preset}Physics-v0" in pettingzoo.parallel_registry
            assert f"hexapod_envs/{preset}Physics-v0" in pettingzoo.aec_registry
            assert f"hexapod_envs/{preset}PhysicsCentral-v0" in gymnasium.registry
        for preset in ("Kafka", "Cruse"):  # and the continuous face's
            assert f"hexapod_envs/{preset}PhysicsContinuous-v0" in pettingzoo.parallel_registry
            assert f"hexapod_envs/{preset}PhysicsContinuous-v0" in pettingzoo.aec_registry
            assert f"hexapod_envs/{preset}PhysicsContinuousCentral-v0" in gymnasium.registry
        print("ok")
        """
    )
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == ["ok"]


@pytest.mark.parametrize("preset", list(PHYSICS_MODULES))
def test_registered_ids_make_the_physics_envs_of_the_presets(preset):
    env_id = pettingzoo_id(f"{preset}Physics")
    par = pettingzoo.make("parallel", env_id)
    assert isinstance(par, PhysicsParallelEnv) and par.max_cycles == PRESETS[preset].max_cycles
    assert par.config.init == PRESETS[preset].kwargs.get("init", "random")
    aec = pettingzoo.make("aec", env_id, max_cycles=3, friction=0.7)
    assert aec.unwrapped.max_cycles == 3 and aec.unwrapped.robots.params.friction == 0.7
    central = gym.make(f"hexapod_envs/{preset}PhysicsCentral-v0")
    assert isinstance(central.unwrapped, PhysicsCentralEnv)
    assert central.spec.max_episode_steps == PRESETS[preset].max_cycles
    vector = gym.make_vec(f"hexapod_envs/{preset}PhysicsCentral-v0", num_envs=2)
    assert isinstance(vector, PhysicsVectorEnv)
    assert vector.max_episode_steps == PRESETS[preset].max_cycles
    assert par.metadata["name"] == PHYSICS_MODULES[preset].rsplit(".", 1)[1]  # kafka_physics_v0


# -- the checkers ----------------------------------------------------------------------------------
CASES = [pytest.param(m.parallel_env, m.env, id=m.__name__.rsplit(".", 1)[-1]) for m in MODULES]
CASES += [
    pytest.param(
        lambda kw=kw, **more: PhysicsParallelEnv(**kw, **more),
        lambda kw=kw, **more: pettingzoo.utils.parallel_to_aec(PhysicsParallelEnv(**kw, **more)),
        id=f"variant{i}",
    )
    for i, kw in enumerate(VARIANTS)
]


@pytest.mark.parametrize(("make_parallel", "make_aec"), CASES)
def test_pettingzoo_checkers(make_parallel, make_aec):
    advice = pettingzoo_checkers_advice(make_parallel, make_aec, render=False)
    assert advice <= DESIGNED_ADVICE


def test_render_and_max_cycles_checkers():
    pzt.render_test(kafka_physics_v0.env)
    pzt.max_cycles_test(kafka_physics_v0)


def _rollout(seed: int, steps: int = 40) -> list:
    env = PhysicsParallelEnv(
        p_fail=0.2, init="random", reset_noise_scale=0.02, terminate_on_fall=False, max_cycles=steps
    )
    actions = np.random.default_rng(99).integers(0, env.model.n_actions, size=(steps, 6))
    trace = [env.reset(seed=seed)]
    for row in actions:
        trace.append(env.step(dict(zip(env.agents, row.tolist(), strict=True))))
    assert not env.agents
    return trace


def test_same_seed_same_trajectory_another_seed_another():
    """With failures drawn, a random start and noisy joints: every observation, reward and info
    of 40 steps, against the same seed and another."""
    first, again, other = _rollout(5), _rollout(5), _rollout(6)
    for a, b in zip(first, again, strict=True):
        assert data_equivalence(a, b)
    assert not data_equivalence(first[0], other[0])
    assert not all(data_equivalence(a, b) for a, b in zip(first[1:], other[1:], strict=True))
    rewards = {step[1]["L1"] for step in first[1:]}
    assert len(rewards) > 20  # physics: distances of every size, not a few table values


@pytest.mark.parametrize("render_mode", [None, "rgb_array"])
def test_gymnasium_and_sb3_checkers(render_mode):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        env = gym.make("hexapod_envs/KafkaPhysicsCentral-v0", render_mode=render_mode)
        check_env(env.unwrapped)
        noisy = gym.make("hexapod_envs/CrusePhysicsCentral-v0", p_fail=0.2, reset_noise_scale=0.02)
        check_env(noisy.unwrapped)
    sb3_check_env(gym.make("hexapod_envs/KafkaPhysicsCentral-v0"))


@pytest.mark.parametrize("env_class", [PhysicsVectorEnv, PhysicsBatchEnv])
def test_next_step_autoreset_and_fresh_arrays(env_class):
    env = env_class(num_envs=2, max_episode_steps=2, init="BCBCBC")
    start, _ = env.reset(seed=0)
    vector = env_class is PhysicsVectorEnv
    stay = np.zeros(2 if vector else (2, 6), dtype=np.int64)
    advance = stay + (63 if vector else 1)
    for t in range(2):
        obs, reward, terminated, truncated, info = env.step(advance)
        assert not terminated.any() and truncated.tolist() == [t == 1] * 2
        assert (info["odometer"] > 5).all()  # BCBCBC -> CACACA walks about 11 clicks
    last = obs.copy()
    obs, reward, terminated, truncated, info = env.step(advance)  # ignored: the robots reset
    np.testing.assert_array_equal(obs, start)
    assert (reward == 0).all() and not terminated.any() and not truncated.any()
    assert (info["odometer"] == 0).all() and not info["fallen"].any()
    if vector:
        np.testing.assert_array_equal(last, [[0, 1, 0, 1, 0, 1]] * 2)  # CACACA...
    obs[:] = 0  # a fresh array: the robots are untouched
    np.testing.assert_array_equal(env.step(stay)[0], start)


# -- options ---------------------------------------------------------------------------------------
def test_the_options_are_the_robots_and_the_bodys():
    config_names = {f.name for f in fields(HexapodConfig)}
    assert set(ROBOT_OPTIONS) | set(REFUSED) == config_names
    assert set(BODY_OPTIONS) == {f.name for f in fields(PhysicsParams)}
    assert not set(ROBOT_OPTIONS) & set(BODY_OPTIONS)  # no name of two meanings
    env = PhysicsParallelEnv(zones=4, p_fail=0.1, rig="ground", friction=0.6)
    assert env.config.zones == 4 and env.config.p_fail == 0.1
    assert env.robots.params == PhysicsParams(rig="ground", friction=0.6)
    assert env.metadata["render_fps"] == pytest.approx(1 / env.robots.params.decision_period)


@pytest.mark.parametrize("make", FACES.values(), ids=FACES.keys())
def test_every_face_refuses_slip_and_unknown_options_and_checks_physical_ones(make):
    with pytest.raises(ValueError, match=r"^slip_std: means nothing for the physics robots .*slip"):
        make(slip_std=0.0)
    with pytest.raises(ValueError, match=r"unknown option\(s\) \['belt_ratio'\].*robot's.*body's"):
        make(belt_ratio=2.0)
    with pytest.raises(ValueError, match=r"^frame_skip: "):
        make(frame_skip=0)
    with pytest.raises(ValueError, match=r"^zones: "):
        make(zones=5)


@pytest.mark.parametrize("env_class", [PhysicsParallelEnv, PhysicsCentralEnv])
def test_docstrings_have_gymnasiums_sections(env_class):
    doc = inspect.cleandoc(env_class.__doc__)
    sections = ["Description", "Action Space", "Observation Space", "Starting State", "Rewards"]
    for section in [*sections, "Episode End", "Information", "Arguments"]:
        assert f"\n## {section}\n" in doc


def test_the_arguments_name_every_option_with_its_default_and_the_parameters_place():
    """The static docstring stays true: every robot option and the env's own arguments, with
    today's defaults, and no name that is not one; the physical parameters by the one place that
    documents them all, each on its field."""
    arguments = inspect.cleandoc(PhysicsParallelEnv.__doc__).split("\n## Arguments\n")[1]
    config = HexapodConfig()
    named = re.findall(r"``([a-z_]+)=([^`]*)``", arguments)
    expected = [(name, repr(getattr(config, name))) for name in ROBOT_OPTIONS]
    expected += [("max_cycles", "100"), ("render_mode", "None")]
    assert sorted(named) == sorted(expected)
    assert ":class:`~hexapod_envs.physics.params.PhysicsParams`" in " ".join(arguments.split())
    assert list(field_docs(PhysicsParams)) == [f.name for f in fields(PhysicsParams)]
    assert "``slip_std`` is refused" in arguments


# -- divergence ------------------------------------------------------------------------------------
def test_a_diverging_simulation_is_an_error_naming_the_step_never_a_reward(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # where MuJoCo writes its MUJOCO_LOG.TXT
    with pytest.raises(PhysicsDivergence, match="diverged in the settling after a reset"):
        kafka_physics_v0.parallel_env(**STIFF).reset(seed=0)
    parallel = kafka_physics_v0.parallel_env()
    parallel.reset(seed=0)
    parallel.step(dict.fromkeys(parallel.agents, 1))
    parallel.robots.simulation.qvel[0, 0] = np.nan
    for _ in range(2):  # and again: never a reward, until reset
        with pytest.raises(PhysicsDivergence, match=r"robot 0 diverged in step 2: .*BADQVEL"):
            parallel.step(dict.fromkeys(parallel.agents, 1))
    parallel.reset(seed=0)
    assert np.isfinite(parallel.step(dict.fromkeys(parallel.agents, 1))[1]["L1"])
    central = gym.make("hexapod_envs/KafkaPhysicsCentral-v0")
    central.reset(seed=0)
    central.unwrapped.robots.simulation.qpos[0, 2] = np.inf
    with pytest.raises(PhysicsDivergence, match="robot 0 diverged in step 1"):
        central.step(0)
    vector = PhysicsVectorEnv(num_envs=2, init="BCBCBC")
    vector.reset(seed=0)
    vector.robots.simulation.qvel[1, 0] = np.nan
    with pytest.raises(PhysicsDivergence, match="robot 1 diverged in step 1"):
        vector.step(np.zeros(2, dtype=np.int64))


# -- what transfers --------------------------------------------------------------------------------
def test_a_kinematic_controller_loads_into_the_physics_env_and_walks(tmp_path):
    kinematic, physics = kafka_v0.parallel_env(), kafka_physics_v0.parallel_env()
    assert physics.variant == kinematic.variant
    tripod_controller(kinematic).save(tmp_path / "tripod.json")
    controller = LookupTableController.load(tmp_path / "tripod.json", physics)
    observations, _ = physics.reset(seed=0)
    rewards, zones = [], []
    while physics.agents:
        observations, reward, _, _, infos = physics.step(controller.act(observations))
        rewards.append(reward["L1"])
        zones.append(infos["L1"]["zones"])
        assert not infos["L1"]["fallen"]
    assert zones[:4] == ["CACACA", "CBCBCB", "ACACAC", "BCBCBC"]  # the tripod, measured
    assert np.mean(rewards) >= 4.0  # of the kinematic 6.0
    tripod_controller(cruse_v0.parallel_env()).save(tmp_path / "cruse.json")
    with pytest.raises(ValueError, match=r"cruse.json: made for the variant"):
        LookupTableController.load(tmp_path / "cruse.json", physics)


def test_a_learner_learns_on_the_physics_env_unchanged():
    env = kafka_physics_v0.parallel_env()
    learner = LEARNERS["hysteretic_q"](env, share="roles", seed=0)
    learner.learn(env, steps=30)
    controller = learner.greedy_controller()
    assert controller.layout.variant == kafka_v0.parallel_env().variant


# -- rendering -------------------------------------------------------------------------------------
def test_rgb_array_frames_come_from_mujoco_and_ansi_is_the_gait_diagram():
    env = kafka_physics_v0.parallel_env(render_mode="rgb_array")
    env.reset(seed=0)
    first = env.render()
    assert first.shape == (360, 480, 3) and first.dtype == np.uint8 and first.std() > 0
    env.step(dict.fromkeys(env.agents, 1))
    assert not np.array_equal(env.render(), first)  # the legs moved
    env.close()
    assert env.render().shape == first.shape  # a new renderer after close
    central = PhysicsCentralEnv(render_mode="rgb_array", init="BCBCBC")
    central.reset(seed=0)
    np.testing.assert_array_equal(central.render(), first)
    text = kafka_physics_v0.parallel_env(render_mode="ansi")
    text.reset(seed=0)
    text.step(dict.fromkeys(text.agents, 1))
    assert text.render().splitlines()[0].startswith("L1 BC")


def test_rgb_array_without_gl_is_an_error_naming_mujoco_gl():
    done = run_python(
        """
        from hexapod_envs import kafka_physics_v0
        env = kafka_physics_v0.parallel_env(render_mode="rgb_array")
        env.reset(seed=0)
        try:
            env.render()
        except RuntimeError as error:
            print(error)
        """,
        MUJOCO_GL="glfw",  # with no display, GLFW makes no context
    )
    assert done.returncode == 0, done.stderr
    assert "MUJOCO_GL='glfw'" in done.stdout and "set MUJOCO_GL=egl" in done.stdout


def test_show_writes_a_gif_of_the_controller_walking_the_body(tmp_path, capsys):
    tripod_controller(kafka_v0.parallel_env()).save(tmp_path / "tripod.json")
    gif = tmp_path / "walk.gif"
    args = ["show", str(tmp_path / "tripod.json"), "--env", "Kafka", "--gait-steps", "3"]
    assert hexapod([*args, "--physics", str(gif)]) == 0
    out = capsys.readouterr().out
    assert f"the GIF is {gif}" in out and "0 falls in 3 steps" in out
    assert Image.open(gif).n_frames == 1 + 3 * 5  # the start, then 5 frames a step
    on_physics = tmp_path / "physics.gif"  # the controller loaded into the physics env
    args = ["show", str(tmp_path / "tripod.json"), "--env", pettingzoo_id("KafkaPhysics")]
    assert hexapod([*args, "--gait-steps", "2", "--physics", str(on_physics)]) == 0
    assert Image.open(on_physics).n_frames == 1 + 2 * 5
