"""The MuJoCo body (hexapod_envs/physics): the robot, its postures, walking, falls, seeding, bad
parameters, divergence and rendering."""

import math
import os
from dataclasses import fields

import mujoco
import numpy as np
import pytest
from fresh_python import run_python

from hexapod_envs import FOUR_ZONES, THREE_ZONES, Discretization, HexapodConfig, HexapodModel
from hexapod_envs.analysis import solve_average_reward, tripod_cycle, tripod_policy
from hexapod_envs.morphology import STROKE, Morphology
from hexapod_envs.physics import (
    PhysicsDivergence,
    PhysicsParams,
    PhysicsRobotBatch,
    build_mjcf,
    measure_agreement,
    zone_postures,
)
from hexapod_envs.physics.engine import default_threads
from hexapod_envs.physics.mjcf import standing_height
from hexapod_envs.physics.postures import Postures, swing_front
from hexapod_envs.physics.walking import walk_body

PARAMS = PhysicsParams()


# -- the robot ---------------------------------------------------------------------------------
@pytest.mark.parametrize("rig", ["treadmill", "ground"])
def test_the_mjcf_builds_for_every_size(rig):
    for n_pairs in range(2, 9):
        m = mujoco.MjModel.from_xml_string(build_mjcf(Morphology(n_pairs), PhysicsParams(rig=rig)))
        legs = 2 * n_pairs
        assert m.nu == 2 * legs
        hinges = [
            m.joint(i).name for i in range(m.njnt) if m.joint(i).name.endswith(("_swing", "_lift"))
        ]
        assert len(hinges) == 2 * legs  # 12 for Kafka's 3 pairs
        assert m.njnt == 2 * legs + (4 if rig == "treadmill" else 1)


@pytest.mark.parametrize("n_pairs", [2, 3, 5])
def test_postures_put_the_feet_where_the_kinematic_model_does_on_both_sides(n_pairs):
    """Positive swing moves a foot forward and positive lift raises it, left and right alike;
    a ground zone's foot stands half a stroke ahead of or behind its mount, on the surface."""
    morphology = Morphology(n_pairs)
    m = mujoco.MjModel.from_xml_string(build_mjcf(morphology, PARAMS))
    d = mujoco.MjData(m)
    postures = zone_postures(THREE_ZONES, PARAMS)
    half = STROKE / 2 * PARAMS.body_unit
    for zone, expected_dx in ((1, half), (2, -half)):  # B in front, C behind
        for name in morphology.names:
            d.joint(f"{name}_swing").qpos, d.joint(f"{name}_lift").qpos = postures[zone]
        mujoco.mj_kinematics(m, d)
        for name in morphology.names:
            foot = d.geom(f"{name}_foot").xpos - d.body(f"{name}_hip").xpos
            assert foot[0] == pytest.approx(expected_dx)
            low = d.geom(f"{name}_foot").xpos[2] - 1.5 * PARAMS.foot_radius
            assert low == pytest.approx(d.body("torso").xpos[2] - standing_height(PARAMS))
    for name in morphology.names:  # A: lifted
        d.joint(f"{name}_swing").qpos, d.joint(f"{name}_lift").qpos = postures[0]
    mujoco.mj_kinematics(m, d)
    heights = [d.geom(f"{name}_foot").xpos[2] for name in morphology.names]
    assert min(heights) > d.body("torso").xpos[2] - standing_height(PARAMS) + 0.03


def test_zone_postures():
    front, lift = swing_front(PARAMS), PARAMS.lift_angle
    np.testing.assert_allclose(
        zone_postures(THREE_ZONES, PARAMS), [[0, lift], [front, 0], [-front, 0]]
    )
    np.testing.assert_allclose(
        zone_postures(FOUR_ZONES, PARAMS), [[-front, lift], [front, lift], [front, 0], [-front, 0]]
    )
    five = Discretization("ABCDE", (None, None, None, "front", "back"))  # three in the air
    np.testing.assert_allclose(
        zone_postures(five, PARAMS)[:, 0], [-front, 0, front, front, -front], atol=1e-12
    )
    assert Postures(THREE_ZONES, PARAMS).stroke_metres == pytest.approx(STROKE * PARAMS.body_unit)


def test_phased_targets():
    """Leaving the ground lifts first; landing swings first; the rest go straight."""
    postures = Postures(THREE_ZONES, PARAMS)
    table = postures.table
    a, b, c = 0, 1, 2
    first, then = postures.targets(np.array(c), np.array(a))
    np.testing.assert_allclose(first, [table[c, 0], table[a, 1]])  # C -> A: lift, swing held
    np.testing.assert_allclose(then, table[a])
    first, then = postures.targets(np.array(a), np.array(b))
    np.testing.assert_allclose(first, [table[b, 0], table[a, 1]])  # A -> B: swing, lift held
    np.testing.assert_allclose(postures.targets(np.array(b), np.array(c)), [table[c], table[c]])


# -- walking -----------------------------------------------------------------------------------
def test_the_kinematic_optimum_walks_the_belt_in_3_zones():
    model = HexapodModel(HexapodConfig(zones=3, init="BCBCBC"))
    walked = walk_body(model, solve_average_reward(model).policy, 40)
    assert walked.speed[0] >= 4.0
    assert walked.falls[0] == 0
    assert set(walked.states[:, 0]) == set(tripod_cycle(model).tolist())  # the tripod, measured


def test_the_abddcc_tripod_walks_the_belt_in_4_zones():
    model = HexapodModel(HexapodConfig(zones=4))
    cycle = tripod_cycle(model)
    walked = walk_body(model, tripod_policy(model), 36, init=model.decode_state(cycle[0]))
    assert walked.speed[0] >= 2.67
    assert walked.falls[0] == 0
    np.testing.assert_array_equal(walked.states[:, 0], np.resize(cycle, 37))


def test_staying_walks_nowhere_and_lifting_every_leg_falls():
    model = HexapodModel(HexapodConfig(zones=3, init="BCBCBC"))
    walked = walk_body(model, np.zeros(model.n_states, dtype=np.int64), 10)
    assert abs(walked.speed[0]) < 0.05
    assert walked.falls[0] == 0
    robot = PhysicsRobotBatch(model, 1)
    rng = np.random.default_rng(0)
    robot.reset(rng, "AAAAAA")
    outcome = robot.step(np.zeros((1, 6), dtype=np.int64), rng)
    assert outcome.fallen[0]
    assert outcome.reward[0] == pytest.approx(outcome.clicks[0] - model.fall_clicks)


def test_the_ground_rig_walks_forward():
    model = HexapodModel(HexapodConfig(zones=3, init="BCBCBC"))
    policy = solve_average_reward(model).policy
    walked = walk_body(model, policy, 16, params=PhysicsParams(rig="ground"))
    assert walked.speed[0] > 2.0
    assert walked.falls[0] == 0


def test_measured_zones_are_the_commanded_ones_when_nothing_blocks_a_leg():
    """From random states, random actions: each leg of a robot that stays up is measured where
    its basis behaviour sent it (faulty legs where their fault holds them). A fallen robot may
    lie on a leg and keep it down."""
    model = HexapodModel(
        HexapodConfig(zones=3, basis="goto", faults={"L2": "stuck", "R1": "lifted"})
    )
    robots = PhysicsRobotBatch(model, 24)
    rng = np.random.default_rng(5)
    robots.reset(rng)
    assert (robots.zones[:, 3] == model.discretization.first_airborne).all()
    compared = 0
    for _ in range(3):
        zones = robots.zones.copy()
        actions = rng.integers(0, model.n_actions, size=(24, 6))
        up = ~robots.step(actions, rng).fallen
        expected, _, _ = model.step(zones, actions)
        np.testing.assert_array_equal(robots.zones[up], expected[up])
        np.testing.assert_array_equal(robots.state, model.encode_state(robots.zones))
        np.testing.assert_array_equal(robots.observe_index(), model.observe_index(robots.zones))
        compared += up.sum()
    assert compared >= 12  # not vacuous


# -- seeding -----------------------------------------------------------------------------------
def trajectory(seed, n_threads=None, steps=25):
    model = HexapodModel(HexapodConfig(p_fail=0.2, init="random"))
    robots = PhysicsRobotBatch(model, 3, n_threads=n_threads)
    rng = np.random.default_rng(seed)
    robots.reset(rng)
    actions = np.random.default_rng(seed + 100).integers(0, 2, size=(steps, 3, 6))
    states, rewards = [robots.state.copy()], []
    for a in actions:
        rewards.append(robots.step(a, rng).reward)
        states.append(robots.state.copy())
    return np.array(states), np.array(rewards), robots.simulation.qpos.copy()


def test_same_seed_same_trajectory_on_any_thread_count_and_another_seed_another():
    states, rewards, qpos = trajectory(7, n_threads=2)
    again = trajectory(7, n_threads=1)
    np.testing.assert_array_equal(states, again[0])
    np.testing.assert_array_equal(rewards, again[1])
    np.testing.assert_array_equal(qpos, again[2])
    other = trajectory(8, n_threads=2)
    assert not np.array_equal(states, other[0])
    assert not np.array_equal(rewards, other[1])


def test_robots_step_on_a_thread_per_core_unless_omp_num_threads_caps_them(monkeypatch):
    cores = os.cpu_count() or 1
    monkeypatch.delenv("OMP_NUM_THREADS", raising=False)
    assert default_threads(64) == cores and default_threads(1) == 1
    for value, expected in (("1", 1), ("1,4", 1), ("64", cores), ("0", cores), ("x", cores)):
        monkeypatch.setenv("OMP_NUM_THREADS", value)
        assert default_threads(64) == expected, value
    monkeypatch.setenv("OMP_NUM_THREADS", "1")
    robots = PhysicsRobotBatch(HexapodModel(HexapodConfig()), 3)
    assert robots.simulation.batch.nthread == 1


def test_a_batch_of_one_is_a_robot_of_a_larger_batch():
    """Without random draws, each robot's physics is its own: robot 0 of 3 is a robot alone."""
    model = HexapodModel(HexapodConfig(init="BCBCBC"))
    policy = solve_average_reward(model).policy
    one, three = PhysicsRobotBatch(model, 1), PhysicsRobotBatch(model, 3)
    rng = np.random.default_rng(0)
    one.reset(rng)
    three.reset(rng)
    for _ in range(8):
        joint = policy[three.state]
        joint[1:] = rng.integers(0, model.n_joint_actions, size=2)
        first = three.step_joint(joint, rng)
        reward, clicks, fallen = one.step_one(int(joint[0]), rng)
        assert (reward, clicks, fallen) == (first.reward[0], first.clicks[0], first.fallen[0])
    np.testing.assert_array_equal(one.simulation.qpos[0], three.simulation.qpos[0])


def test_reset_of_a_mask_and_of_per_robot_starts():
    model = HexapodModel(HexapodConfig(init="BCBCBC"))
    robots = PhysicsRobotBatch(model, 3)
    rng = np.random.default_rng(0)
    robots.reset(rng)
    robots.step_joint(np.full(3, model.n_joint_actions - 1), rng)
    moved = robots.state.copy()
    starts = model.decode_state(np.array([5, 9]))
    robots.reset(rng, starts, mask=np.array([True, False, True]))
    np.testing.assert_array_equal(robots.state, [5, moved[1], 9])
    assert robots.odometer[0] == robots.odometer[2] == 0 and robots.steps.tolist() == [0, 1, 0]
    with pytest.raises(ValueError, match="init"):
        robots.reset(rng, starts)  # two starts for three robots


def test_integer_odometer_and_no_slip_noise():
    model = HexapodModel(HexapodConfig(init="BCBCBC", odometer="integer"))
    policy = solve_average_reward(model).policy
    robot = PhysicsRobotBatch(model, 1)
    rng = np.random.default_rng(0)
    robot.reset(rng)
    total = sum(robot.step_joint(policy[robot.state], rng).reward[0] for _ in range(6))
    assert total == math.floor(robot.odometer[0]) > 0
    with pytest.raises(ValueError, match=r"^slip_std: the body takes none .*friction"):
        PhysicsRobotBatch(HexapodModel(HexapodConfig(slip_std=0.1)), 1)


# -- bad input and divergence ------------------------------------------------------------------
POSITIVE = [0.0, -1.0, float("nan"), float("inf"), "1", True]
NON_NEGATIVE = [-1.0, float("nan"), float("inf"), "1", None]
BAD = {
    "rig": ["belt", 3, None],
    **dict.fromkeys(
        ["body_unit", "torso_mass", "torso_thickness", "hip_mass", "leg_mass", "foot_mass"],
        POSITIVE,
    ),
    **dict.fromkeys(["leg_reach", "leg_drop", "foot_radius", "swing_kp", "lift_kp"], POSITIVE),
    **dict.fromkeys(["timestep", "belt_mass"], POSITIVE),
    **dict.fromkeys(
        ["swing_timeconst", "lift_timeconst", "swing_damping", "lift_damping"], NON_NEGATIVE
    ),
    **dict.fromkeys(["armature", "friction", "belt_damping", "settle_time"], NON_NEGATIVE),
    **dict.fromkeys(["touch_margin", "reset_noise_scale"], NON_NEGATIVE),
    "lift_angle": [0.0, 1.6, float("nan")],
    "frame_skip": [0, 2.5, True, "75", 10**7],
    "phase_delay": [1.0, -0.1, float("nan")],
    "fall_height": [1.0, -0.1],
    "fall_tilt": [0.0, 1.6],
}


def test_every_parameter_has_its_bad_values_refused_by_name():
    assert set(BAD) == {f.name for f in fields(PhysicsParams)}
    for name, values in BAD.items():
        for value in values:
            with pytest.raises(ValueError, match=f"^{name}: "):
                PhysicsParams(**{name: value})


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"foot_radius": 1e-9}, r"^foot_radius: expected a finite number in \[0.001, 10.0\]"),
        ({"body_unit": 1e-6}, r"^body_unit: expected a finite number in \[0.01, 10.0\]"),
        ({"foot_mass": 1e-9}, r"^foot_mass: expected a finite number in \[0.0001, 1000.0\]"),
        ({"timestep": 1e-9}, r"^timestep: expected a finite number in \[1e-06, 0.1\]"),
        ({"frame_skip": 10**7}, r"^frame_skip: expected an integer from 1 to 10000, got 10000000"),
        (
            {"settle_time": 1e6},
            r"^settle_time: expected at most 100000 substeps of timestep 0.004 \(400 s\), got "
            r"1000000.0 \(250000000 substeps\)",
        ),
        ({"timestep": 1e-6}, r"^settle_time: .* got 0.5 \(500000 substeps\)"),
    ],
)
def test_parameters_are_bounded_by_what_the_model_can_simulate(changes, message):
    with pytest.raises(ValueError, match=message):
        PhysicsParams(**changes)
    PhysicsParams(timestep=1e-5, frame_skip=10_000, foot_radius=1e-3, body_unit=0.01)  # the ends


def test_a_long_simulation_stops_at_ctrl_c():
    done = run_python(
        """
        import os, signal, threading, time
        import numpy as np
        from hexapod_envs import HexapodConfig, HexapodModel
        from hexapod_envs.physics import PhysicsParams, PhysicsRobotBatch
        signal.signal(signal.SIGINT, signal.default_int_handler)  # a test runner may ignore it
        params = PhysicsParams(settle_time=100.0, timestep=0.001)  # 1e5 substeps a reset
        robots = PhysicsRobotBatch(HexapodModel(HexapodConfig()), 16, params, n_threads=1)
        threading.Timer(0.5, os.kill, (os.getpid(), signal.SIGINT)).start()
        start = time.monotonic()
        try:
            robots.reset(np.random.default_rng(0))  # some 25 s of simulation
        except KeyboardInterrupt:
            print(time.monotonic() - start < 3)
        """
    )
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == ["True"]


def test_mujocos_own_warning_is_held_where_the_package_raises_its_own(tmp_path):
    done = run_python(
        f"""
        import os
        os.chdir({str(tmp_path)!r})
        import numpy as np
        from hexapod_envs import HexapodConfig, HexapodModel
        from hexapod_envs.physics import PhysicsParams, PhysicsRobotBatch
        stiff = PhysicsParams(swing_kp=1e4, swing_damping=0.0, armature=0.0, swing_timeconst=0.0)
        robots = PhysicsRobotBatch(HexapodModel(HexapodConfig()), 2, stiff)
        try:
            robots.reset(np.random.default_rng(0))
        except RuntimeError as error:
            print(type(error).__name__, "BADQACC" in str(error))
        """,
    )
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == ["PhysicsDivergence", "True"]
    assert "QACC" not in done.stderr and not (tmp_path / "MUJOCO_LOG.TXT").exists()


def test_inconsistent_and_unknown_parameters():
    with pytest.raises(ValueError, match="leg_reach"):
        PhysicsParams(leg_reach=0.03)  # shorter than half a stroke
    with pytest.raises(ValueError, match="torso_thickness"):
        PhysicsParams(torso_thickness=0.2)
    model = HexapodModel(HexapodConfig())
    for kwargs, option in (
        ({"n": 0}, "n"),
        ({"n": 1, "n_threads": 0}, "n_threads"),
        ({"n": 1, "params": {"rig": "ground"}}, "params"),
    ):
        with pytest.raises(ValueError, match=option):
            PhysicsRobotBatch(model, **kwargs)


def test_a_diverging_simulation_raises_naming_the_step(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # where MuJoCo writes its MUJOCO_LOG.TXT
    model = HexapodModel(HexapodConfig(init="BCBCBC"))
    stiff = PhysicsParams(swing_kp=1e4, swing_damping=0.0, armature=0.0, swing_timeconst=0.0)
    with pytest.raises(PhysicsDivergence, match=r"settling after a reset.*BADQACC"):
        PhysicsRobotBatch(model, 1, stiff).reset(np.random.default_rng(0))
    robots = PhysicsRobotBatch(model, 2)
    rng = np.random.default_rng(0)
    robots.reset(rng)
    robots.step_joint(np.zeros(2, dtype=np.int64), rng)
    robots.simulation.qvel[1, 0] = np.nan
    with pytest.raises(PhysicsDivergence, match="robot 1 diverged in step 2"):
        robots.step_joint(np.zeros(2, dtype=np.int64), rng)


# -- agreement with the kinematic model ----------------------------------------------------------
def test_agreement_is_measured():
    model = HexapodModel(HexapodConfig())
    agreement = measure_agreement(model, pairs=24, batch=12)
    assert agreement.pairs == 24
    for name in ("fall_agreement", "kinematic_falls", "physics_falls", "next_state_agreement"):
        assert 0.0 <= getattr(agreement, name) <= 1.0
    assert agreement.missed_falls + agreement.extra_falls == pytest.approx(
        1 - agreement.fall_agreement
    )
    assert -1.0 <= agreement.reward_correlation <= 1.0
    k, p = agreement.kinematic_falls, agreement.physics_falls
    assert agreement.chance == pytest.approx(k * p + (1 - k) * (1 - p))


# -- rendering ---------------------------------------------------------------------------------
def test_frames_and_a_gif_render_headless(tmp_path):
    gif = tmp_path / "walk.gif"
    done = run_python(
        f"""
        import numpy as np
        from PIL import Image
        from hexapod_envs import HexapodConfig, HexapodModel
        from hexapod_envs.analysis import solve_average_reward
        from hexapod_envs.physics import PhysicsRobotBatch, walk_body
        from hexapod_envs.physics.render import PhysicsRenderer, walk_gif
        model = HexapodModel(HexapodConfig(init="BCBCBC", p_fail=0.2))
        robots = PhysicsRobotBatch(model, 2)
        robots.reset(np.random.default_rng(0))
        frame = PhysicsRenderer(robots, 64, 48).frame(1)
        assert frame.shape == (48, 64, 3) and frame.dtype == np.uint8 and frame.std() > 0
        policy = solve_average_reward(model).policy
        _, walked = walk_gif({str(gif)!r}, model, policy, steps=2, seed=3,
                             frames_per_step=2, width=64, height=48)
        print(Image.open({str(gif)!r}).n_frames)
        alone = walk_body(model, policy, 2, seed=3)  # not rendered: the same walk
        print(all(np.array_equal(getattr(walked, f), getattr(alone, f))
                  for f in ("reward", "clicks", "fallen", "states")))
        """,
        MUJOCO_GL="egl",
    )
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == ["5", "True"]  # the start, then 2 frames per step


def test_a_gif_is_streamed_its_memory_does_not_grow_with_its_length(tmp_path):
    done = run_python(
        f"""
        import tracemalloc
        from hexapod_envs import HexapodConfig, HexapodModel
        from hexapod_envs.analysis import solve_average_reward
        from hexapod_envs.physics.render import walk_gif
        model = HexapodModel(HexapodConfig(init="BCBCBC"))
        policy = solve_average_reward(model).policy
        for steps in (2, 2, 14):  # the first warms the renderer up
            tracemalloc.start()
            walk_gif({str(tmp_path / "walk.gif")!r}, model, policy, steps=steps, seed=3)
            print(tracemalloc.get_traced_memory()[1])
            tracemalloc.stop()
        """,
        MUJOCO_GL="egl",
    )
    assert done.returncode == 0, done.stderr
    _, short, long = map(int, done.stdout.split())
    assert long - short < 2**20  # 60 more frames of 480 x 360 x 3 bytes: 31 MB if kept


@pytest.mark.parametrize("gl", [{}, {"MUJOCO_GL": "glfw"}], ids=["unset", "glfw"])
def test_a_second_render_after_a_failed_gl_context_raises_the_same_error(gl):
    done = run_python(
        """
        from hexapod_envs import HexapodConfig, HexapodModel
        from hexapod_envs.physics import PhysicsRobotBatch
        from hexapod_envs.physics.render import PhysicsRenderer
        robots = PhysicsRobotBatch(HexapodModel(HexapodConfig()), 1)
        for attempt in range(3):
            try:
                PhysicsRenderer(robots)
            except RuntimeError as error:
                print(str(error).split(" (")[0])
        """,
        **gl,
    )
    assert done.returncode == 0, done.stderr  # not 134: the second attempt did not abort
    lines = done.stdout.splitlines()
    assert len(lines) == 3 and len(set(lines)) == 1
    assert lines[0].startswith("MuJoCo could not create an OpenGL context to render")


def test_no_gl_context_is_an_error_that_names_mujoco_gl():
    done = run_python(
        """
        import numpy as np
        from hexapod_envs import HexapodConfig, HexapodModel
        from hexapod_envs.physics import PhysicsRobotBatch
        from hexapod_envs.physics.render import PhysicsRenderer
        robots = PhysicsRobotBatch(HexapodModel(HexapodConfig()), 1)
        try:
            PhysicsRenderer(robots)
        except RuntimeError as error:
            print(error)
        """,
        MUJOCO_GL="glfw",  # with no display, GLFW makes no context
    )
    assert done.returncode == 0, done.stderr
    assert "MUJOCO_GL='glfw'" in done.stdout and "MUJOCO_GL=egl" in done.stdout
