"""The continuous face of the MuJoCo body (hexapod_envs/physics/continuous.py) and its reference
controllers (hexapod_envs/physics/references.py): the checkers, the same body as the discrete
face, its observations' layout and mirror symmetry, its rewards per simulated second, every bad
input."""

from __future__ import annotations

import copy
import inspect
import pickle
import re
import warnings

import gymnasium as gym
import numpy as np
import pettingzoo
import pettingzoo.test as pzt
import pytest
from checkers import DESIGNED_ADVICE, pettingzoo_checkers_advice
from gymnasium.utils.env_checker import check_env, data_equivalence
from stable_baselines3.common.env_checker import check_env as sb3_check_env

from hexapod_envs import cruse_physics_continuous_v0, kafka_physics_continuous_v0
from hexapod_envs.analysis import tripod_policy
from hexapod_envs.config import HexapodConfig
from hexapod_envs.model import HexapodModel
from hexapod_envs.physics import PhysicsDivergence, walk_body
from hexapod_envs.physics.backend import ROBOT_OPTIONS
from hexapod_envs.physics.continuous import (
    CONTINUOUS_REFUSED,
    TORSO,
    PhysicsContinuousCentralEnv,
    PhysicsContinuousParallelEnv,
)
from hexapod_envs.physics.layout import TORSO_LATERAL
from hexapod_envs.physics.references import (
    SinusoidalTripod,
    ZonePostureController,
    run_controller,
)
from hexapod_envs.presets import PRESETS
from hexapod_envs.registration import CONTINUOUS_MODULES, pettingzoo_id

MODULES = [kafka_physics_continuous_v0, cruse_physics_continuous_v0]
UNBOUNDED_ADVICE = {
    "Agent's maximum observation space value is infinity. This is probably too high",
    "Agent's minimum observation space value is -infinity. This is probably too low.",
}
"""Joint angles and velocities are unbounded, as in Gymnasium's MuJoCo envs (a speed past
``ABSURD_SPEED`` is a divergence, an error, never an observation)."""
KAFKA = HexapodModel(HexapodConfig(zones=3, coupling="full", init="BCBCBC"))


# -- registration (its ids without mujoco: test_physics_envs.py) and the checkers ---------------
@pytest.mark.parametrize("preset", list(CONTINUOUS_MODULES))
def test_registered_ids_make_the_presets_robots_on_the_continuous_face(preset):
    par = pettingzoo.make("parallel", pettingzoo_id(f"{preset}PhysicsContinuous"))
    assert isinstance(par, PhysicsContinuousParallelEnv)
    assert par.max_cycles == PRESETS[preset].max_cycles
    assert par.config.coupling == PRESETS[preset].kwargs["coupling"]
    aec = pettingzoo.make("aec", pettingzoo_id(f"{preset}PhysicsContinuous"), friction=0.7)
    assert aec.unwrapped.robots.params.friction == 0.7
    central = gym.make(f"hexapod_envs/{preset}PhysicsContinuousCentral-v0", control_period=0.06)
    assert isinstance(central.unwrapped, PhysicsContinuousCentralEnv)
    assert central.spec.max_episode_steps == PRESETS[preset].max_cycles
    assert central.unwrapped.body.substeps == 15
    assert par.metadata["name"] == CONTINUOUS_MODULES[preset].rsplit(".", 1)[1]


@pytest.mark.parametrize("module", MODULES, ids=lambda m: m.__name__.rsplit(".", 1)[-1])
def test_pettingzoo_checkers(module):
    advice = pettingzoo_checkers_advice(module.parallel_env, module.env, render=False)
    assert advice <= DESIGNED_ADVICE | UNBOUNDED_ADVICE


def test_render_and_max_cycles_checkers():
    pzt.render_test(kafka_physics_continuous_v0.env)
    pzt.max_cycles_test(kafka_physics_continuous_v0)


@pytest.mark.parametrize("render_mode", [None, "rgb_array"])
def test_gymnasium_and_sb3_checkers(render_mode):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        env = gym.make("hexapod_envs/KafkaPhysicsContinuousCentral-v0", render_mode=render_mode)
        check_env(env.unwrapped)
        noisy = gym.make("hexapod_envs/CrusePhysicsContinuousCentral-v0", reset_noise_scale=0.02)
        check_env(noisy.unwrapped)
    unbounded = {
        "A Box observation space maximum value is infinity. This is probably too high.",
        "A Box observation space minimum value is -infinity. This is probably too low.",
    }
    assert {
        str(w.message).removeprefix("\x1b[33mWARN: ").removesuffix("\x1b[0m") for w in caught
    } <= unbounded
    sb3_check_env(gym.make("hexapod_envs/KafkaPhysicsContinuousCentral-v0"))


# -- one body, two faces ---------------------------------------------------------------------------
def test_the_dp_tripod_through_zone_postures_walks_as_on_the_discrete_face():
    """100 decisions from BCBCBC, 5 control periods each: within 5% of the discrete face (the
    servos see the same targets, so it is the same walk)."""
    discrete = walk_body(KAFKA, tripod_policy(KAFKA), 100, init="BCBCBC")
    env = kafka_physics_continuous_v0.parallel_env(control_period=0.06)
    controller = ZonePostureController(env.body, tripod_policy(KAFKA))
    walked = run_controller(env, controller, 500, init="BCBCBC")
    assert discrete.speed[0] > 5.0 and discrete.falls[0] == 0
    assert walked.clicks_per_decision == pytest.approx(discrete.speed[0], rel=0.05)
    assert not walked.fallen.any()
    with pytest.raises(ValueError, match=r"^control_period: expected a divisor of the phase"):
        ZonePostureController(kafka_physics_continuous_v0.parallel_env().body, tripod_policy(KAFKA))


def test_the_sinusoidal_tripod_walks_near_the_dp_tripods_speed_without_a_fall():
    env = kafka_physics_continuous_v0.parallel_env(control_period=0.02)
    walked = run_controller(env, SinusoidalTripod(env.body), 500, init="BCBCBC")  # 10 s
    assert 0.95 * 5.29 < walked.clicks_per_decision < 1.2 * 5.29
    assert not walked.fallen.any()
    slow = run_controller(env, SinusoidalTripod(env.body, period=1.2), 500, init="BCBCBC")
    assert slow.clicks_per_decision < walked.clicks_per_decision
    for bad in ({"period": 0}, {"swing_amplitude": 2.5}, {"lift_amplitude": -1}):
        with pytest.raises(ValueError, match=rf"^{next(iter(bad))}: "):
            SinusoidalTripod(env.body, **bad)


def test_rewards_per_simulated_second_do_not_depend_on_the_control_period():
    """The same targets held for one decision period or as three shorter ones: the same clicks;
    a fall costs its share of the discrete face's penalty per control period."""
    long = PhysicsContinuousCentralEnv(init="BCBCBC", zones=3)
    short = PhysicsContinuousCentralEnv(init="BCBCBC", zones=3, control_period=0.1)
    action = np.tile([0.5, -0.31], 6).astype(np.float32)
    long.reset(seed=0)
    short.reset(seed=0)
    clicks = long.step(action)[4]["displacement"]
    parts = [short.step(action)[4]["displacement"] for _ in range(3)]
    assert sum(parts) == pytest.approx(clicks, abs=1e-6) and clicks != 0
    lifted = np.tile([0.0, 1.0], 6).astype(np.float32)  # every leg up: a fall
    _, reward, _, _, info = short.step(lifted)
    assert info["fallen"]
    penalty = short.model.fall_clicks * 25 / 75
    assert reward == pytest.approx(info["displacement"] - penalty)


def test_same_seed_same_trajectory_another_seed_another():
    def rollout(seed):
        env = PhysicsContinuousParallelEnv(init="random", reset_noise_scale=0.02, max_cycles=30)
        actions = np.random.default_rng(7).uniform(-1, 1, (30, 6, 2)).astype(np.float32)
        trace = [env.reset(seed=seed)]
        trace += [env.step(dict(zip(env.possible_agents, row, strict=True))) for row in actions]
        return trace

    first, again, other = rollout(3), rollout(3), rollout(4)
    assert all(data_equivalence(a, b) for a, b in zip(first, again, strict=True))
    assert not data_equivalence(first[0], other[0])


@pytest.mark.parametrize("face", ["parallel", "central"])
def test_a_copied_or_pickled_env_continues_the_same_trajectory(face):
    env = (
        kafka_physics_continuous_v0.parallel_env(control_period=0.06)
        if face == "parallel"
        else PhysicsContinuousCentralEnv(control_period=0.06)
    )
    actions = np.random.default_rng(3).uniform(-1, 1, size=(8, 12)).astype(np.float32)

    def walked(env, rows) -> list:
        trail = []
        for row in rows:
            if face == "parallel":
                legs = dict(zip(env.possible_agents, row.reshape(-1, 2), strict=True))
                observations, rewards, *_ = env.step(legs)
                trail.append((repr(observations), repr(rewards)))
            else:
                observation, reward, *_ = env.step(row)
                trail.append((repr(observation), repr(reward)))
        return trail

    env.reset(seed=4)
    walked(env, actions[:2])
    copies = [copy.deepcopy(env), pickle.loads(pickle.dumps(env))]
    expected = walked(env, actions[2:])
    for twin in copies:
        assert walked(twin, actions[2:]) == expected


# -- observations ----------------------------------------------------------------------------------
def test_observations_follow_the_documented_layout_and_the_state_is_every_joint_and_the_torso():
    env = cruse_physics_continuous_v0.parallel_env(init="BCBCBC")
    observations, _ = env.reset(seed=0)
    sim, layout = env.robots.simulation, env.robots.layout
    angles = layout.leg_angles(sim.qpos)[0]
    velocities = layout.leg_velocities(sim.qvel)[0]
    torso = layout.torso_reading(sim.qvel, sim.kinematics)[0]
    for i, agent in enumerate(env.possible_agents):
        obs = observations[agent]
        assert obs.dtype == np.float32 and env.observation_space(agent).contains(obs)
        np.testing.assert_allclose(obs[:2], angles[i], rtol=1e-6)
        np.testing.assert_allclose(obs[2:4], velocities[i], rtol=1e-6, atol=1e-7)
        sign = np.ones(TORSO)
        sign[TORSO_LATERAL] = -1.0 if env.model.morphology.side[i] else 1.0
        np.testing.assert_allclose(obs[4 : 4 + TORSO], sign * torso, rtol=1e-6, atol=1e-9)
        seen = env.model.neighbours[i][1:]  # sparse coupling: 2 or 3 coupled legs
        np.testing.assert_allclose(obs[4 + TORSO :], angles[seen].ravel(), rtol=1e-6)
    assert abs(torso[0] - layout.stand) < 0.01 and torso[3] == pytest.approx(1.0, abs=1e-3)
    state = env.state()
    assert state.dtype == np.float32 and env.state_space.contains(state)
    expected = np.concatenate([angles.ravel(), velocities.ravel(), torso])
    np.testing.assert_allclose(state, expected, rtol=1e-6, atol=1e-9)


def test_mirroring_the_robot_maps_each_legs_observation_to_its_partners():
    """Mirrored readings (legs swapped with their partners, the lateral torso readings negated)
    give every leg the observation its partner had."""
    env = kafka_physics_continuous_v0.parallel_env()
    body = env.body
    rng = np.random.default_rng(0)
    n = env.model.n_legs
    angles, velocities, torso = (
        rng.normal(size=(n, 2)),
        rng.normal(size=(n, 2)),
        rng.normal(size=TORSO),
    )
    mirror = env.model.morphology.mirror
    mirrored_torso = torso.copy()
    mirrored_torso[TORSO_LATERAL] *= -1

    def observations(a, v, t):
        flipped = t.copy()
        flipped[TORSO_LATERAL] *= -1
        readings = np.concatenate([a.ravel(), v.ravel(), t, flipped])
        return [readings[index] for index in body.observation_indices]

    before = observations(angles, velocities, torso)
    after = observations(angles[mirror], velocities[mirror], mirrored_torso)
    for i in range(n):
        np.testing.assert_array_equal(after[mirror[i]], before[i])


# -- actions ---------------------------------------------------------------------------------------
def test_actions_map_linearly_onto_the_servos_ranges_and_are_clipped():
    env = PhysicsContinuousCentralEnv()
    body = env.body
    low, high = body.servo_range[:, 0], body.servo_range[:, 1]
    ends = np.array([[-1.0, -1.0], [1.0, 1.0], [0.0, 0.0], [3.0, -7.0]])
    np.testing.assert_allclose(body.targets(ends), [low, high, (low + high) / 2, [high[0], low[1]]])
    postures = env.robots.postures.table
    np.testing.assert_allclose(body.targets(body.actions(postures)), postures)
    assert (np.abs(body.actions(postures)) < 1).all()  # every zone's posture within the range


# -- bad input -------------------------------------------------------------------------------------
def test_every_bad_input_is_a_clear_error():
    for bad in (0.005, 0.0, -0.3, float("nan"), "0.3", 40.004):  # 40.004 s: 10001 substeps
        with pytest.raises(ValueError, match=r"^control_period: "):
            PhysicsContinuousParallelEnv(control_period=bad)
    for option in CONTINUOUS_REFUSED:
        with pytest.raises(ValueError, match=rf"^{option}: means nothing"):
            PhysicsContinuousParallelEnv(**{option: PRESETS["HexapodGait"].kwargs.get(option, 0)})
    with pytest.raises(ValueError, match=r"^friction: "):
        PhysicsContinuousCentralEnv(friction=-1)
    with pytest.raises(ValueError, match=r"unknown option\(s\) \['wheels'\]"):
        PhysicsContinuousCentralEnv(wheels=4)
    env = PhysicsContinuousParallelEnv()
    with pytest.raises(RuntimeError, match="not reset"):
        env.step({})
    env.reset(seed=0)
    good = {agent: np.zeros(2, np.float32) for agent in env.agents}
    for actions, message in (
        ({**good, "L1": np.zeros(3)}, r"^actions\['L1'\]: expected 2 finite"),
        ({**good, "R2": np.array([np.nan, 0.0])}, r"^actions\['R2'\]: expected 2 finite"),
        ({k: v for k, v in good.items() if k != "L3"}, r"no action for agent\(s\) \['L3'\]"),
        ({**good, "L9": np.zeros(2)}, r"unknown agent\(s\) \['L9'\]"),
        ([0.0] * 12, r"^actions: expected a dict"),
    ):
        with pytest.raises(ValueError, match=message):
            env.step(actions)
    with pytest.warns(UserWarning, match=r"^options: unknown key\(s\) \['speed'\] ignored"):
        env.reset(options={"speed": 1})
    with pytest.raises(ValueError, match=r"^options: expected None or a dict"):
        env.reset(options=[1])
    central = PhysicsContinuousCentralEnv()
    with pytest.raises(gym.error.ResetNeeded):
        central.step(np.zeros(12, np.float32))
    central.reset(seed=0)
    with pytest.raises(ValueError, match=r"^action: expected 12 finite"):
        central.step(np.zeros(11, np.float32))


def test_a_diverging_simulation_is_an_error_naming_the_step_never_a_reward(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # where MuJoCo writes its MUJOCO_LOG.TXT
    env = PhysicsContinuousCentralEnv()
    env.reset(seed=0)
    env.step(np.zeros(12, np.float32))
    env.robots.simulation.qvel[0, 0] = np.nan
    for _ in range(2):
        with pytest.raises(PhysicsDivergence, match=r"robot 0 diverged in step 2"):
            env.step(np.zeros(12, np.float32))
    env.reset(seed=0)
    assert np.isfinite(env.step(np.zeros(12, np.float32))[1])


# -- documentation and rendering -------------------------------------------------------------------
@pytest.mark.parametrize("env_class", [PhysicsContinuousParallelEnv, PhysicsContinuousCentralEnv])
def test_docstrings_have_gymnasiums_sections(env_class):
    doc = inspect.cleandoc(env_class.__doc__)
    sections = ["Description", "Action Space", "Observation Space", "Starting State", "Rewards"]
    for section in [*sections, "Episode End", "Information", "Arguments"]:
        assert doc.count(f"\n## {section}\n") == 1


def arguments(env_class) -> str:
    return inspect.cleandoc(env_class.__doc__).split("\n## Arguments\n")[1]


def signature_defaults(env_class) -> list[tuple[str, str]]:
    parameters = inspect.signature(env_class.__init__).parameters.values()
    return [(p.name, repr(p.default)) for p in parameters if p.default is not p.empty]


def test_the_arguments_name_every_option_with_its_default_and_the_parameters_place():
    """The static docstrings stay true: the parallel env's names every robot option it takes
    and its own arguments, with today's defaults, and no name that is not one, names each
    refused option and refers to the one place that documents every physical parameter; the
    central env's names its own arguments."""
    text = arguments(PhysicsContinuousParallelEnv)
    config = HexapodConfig()
    named = re.findall(r"``([a-z_]+)=([^`]*)``", text)
    taken = [name for name in ROBOT_OPTIONS if name not in CONTINUOUS_REFUSED]
    expected = [(name, repr(getattr(config, name))) for name in taken]
    expected += signature_defaults(PhysicsContinuousParallelEnv)
    assert sorted(named) == sorted(expected)
    words = " ".join(text.split())
    for name in CONTINUOUS_REFUSED:
        assert f"``{name}``" in words
    assert ":class:`~hexapod_envs.physics.params.PhysicsParams`" in words
    central = re.findall(r"``([a-z_]+)=([^`]*)``", arguments(PhysicsContinuousCentralEnv))
    assert sorted(central) == sorted(signature_defaults(PhysicsContinuousCentralEnv))


def test_rgb_array_frames_come_from_mujoco_and_ansi_is_the_measured_gait():
    env = PhysicsContinuousParallelEnv(render_mode="rgb_array", init="BCBCBC")
    env.reset(seed=0)
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.shape == (360, 480, 3) and frame.std() > 5
    env.close()
    ansi = PhysicsContinuousParallelEnv(render_mode="ansi", init="BCBCBC")
    ansi.reset(seed=0)
    text = ansi.render()
    assert all(name in text for name in ansi.possible_agents)
    assert ansi.metadata["render_fps"] == pytest.approx(1 / 0.3)
