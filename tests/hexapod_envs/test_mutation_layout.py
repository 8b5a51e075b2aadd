"""What :class:`BodyLayout` reads from a real robot's state: the fall test clause by clause (each
decides a case no other one does, and its thresholds are strict), divergence and its reasons,
the odometer, and the continuous face's readings (the torso's, the legs' velocities, the servos'
range)."""

import math

import numpy as np
import pytest

from hexapod_envs import HexapodConfig, HexapodModel
from hexapod_envs.physics import PhysicsParams, PhysicsRobotBatch
from hexapod_envs.physics.layout import ABSURD_HEIGHTS, ABSURD_SPEED, TORSO_READING, Kinematics


@pytest.fixture(scope="module")
def standing():
    """A robot settled with every foot on the belt (zones ``BCBCBC``): its layout and a copy of
    its kinematics."""
    robot = PhysicsRobotBatch(HexapodModel(HexapodConfig(zones=3, init="BCBCBC")), 1)
    robot.reset(np.random.default_rng(0))
    sim = robot.simulation
    kin = Kinematics.of(lambda name: getattr(sim.kinematics, name).copy())
    return sim.layout, kin, sim.params


def copied(kin: Kinematics) -> Kinematics:
    """A copy of ``kin`` to edit."""
    return Kinematics.of(lambda name: getattr(kin, name).copy())


def lowest_feet(layout, kin, params) -> np.ndarray:
    """``[n_legs]`` each foot capsule's lowest point above the belt, from its pose."""
    axis_z = np.abs(kin.geom_xmat[0, layout.feet, 8])
    centre = kin.geom_xpos[0, layout.feet, 2]
    return centre - params.foot_radius - layout.foot_half_length * axis_z


def test_a_standing_robot_is_up_and_its_feet_rest_on_the_belt(standing):
    layout, kin, params = standing
    assert np.abs(lowest_feet(layout, kin, params)).max() < params.touch_margin
    assert not layout.fallen(kin, np.zeros((1, 6), dtype=bool))[0]


@pytest.mark.parametrize("leg", range(6))
def test_leaning_on_a_foot_its_servo_holds_lifted_is_a_fall(standing, leg):
    """The same pose, the same torso: a foot pressed on the belt is a fall as soon as its servo
    means it to be in the air (and only that foot's lift matters)."""
    layout, kin, _ = standing
    lifted = np.zeros((1, 6), dtype=bool)
    lifted[0, leg] = True
    assert layout.fallen(kin, lifted)[0]


def test_a_lifted_foot_clear_of_the_belt_is_no_fall(standing):
    """A foot its servo holds lifted is no fall once its lowest point is clear of the belt by
    more than ``touch_margin``."""
    layout, kin, params = standing
    raised = copied(kin)
    foot = layout.feet[0]
    raised.geom_xpos[0, foot, 2] += 2 * params.touch_margin
    lifted = np.zeros((1, 6), dtype=bool)
    lifted[0, 0] = True
    assert not layout.fallen(raised, lifted)[0]


def pitched(kin: Kinematics, torso: int, angle: float, height: float) -> Kinematics:
    """``kin`` with the torso's centre at ``height``, pitched nose down by ``angle`` (rad)."""
    out = copied(kin)
    c, s = math.cos(angle), math.sin(angle)
    out.xmat[0, torso] = [c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c]
    out.xpos[0, torso, 2] = height
    return out


def test_a_torso_corner_on_the_belt_is_a_fall_though_high_and_hardly_tilted():
    """A longer body (5 pairs) pitched under ``fall_tilt``, its centre above ``fall_height``:
    only its lowest corner, on the belt, makes it a fall."""
    robot = PhysicsRobotBatch(HexapodModel(HexapodConfig(zones=3, n_pairs=5)), 1)
    robot.reset(np.random.default_rng(0))
    sim = robot.simulation
    layout, params = sim.layout, sim.params
    angle = 0.9 * params.fall_tilt
    hx, _, hz = layout.half_size
    corner = math.sin(angle) * hx + math.cos(angle) * hz  # the centre's height over its corner
    high = params.fall_height * layout.stand + 1e-3
    up = np.zeros((1, 2 * 5), dtype=bool)
    assert corner > high  # the corner can reach the belt with the centre this high
    touching = pitched(sim.kinematics, layout.torso, angle, corner)
    clear = pitched(sim.kinematics, layout.torso, angle, corner + 2 * params.touch_margin)
    assert layout.fallen(touching, up)[0]
    assert not layout.fallen(clear, up)[0]


def test_a_lying_foot_is_clear_of_the_belt_by_its_radius_alone(standing):
    """A foot capsule lying flat (its axis horizontal) reaches down its radius, not its half
    length: held lifted a little more than ``touch_margin`` above that, it is no fall."""
    layout, kin, params = standing
    lying = copied(kin)
    foot = layout.feet[2]
    lying.geom_xmat[0, foot] = [0.0, 0.0, 1.0, 0.0, 1.0, 0.0, -1.0, 0.0, 0.0]  # axis along x
    lying.geom_xpos[0, foot, 2] = params.foot_radius + 2 * params.touch_margin
    lifted = np.zeros((1, 6), dtype=bool)
    lifted[0, 2] = True
    assert not layout.fallen(lying, lifted)[0]
    lying.geom_xpos[0, foot, 2] = params.foot_radius
    assert layout.fallen(lying, lifted)[0]


def test_the_height_and_tilt_thresholds_are_strict(standing):
    """A torso exactly at ``fall_height`` of its standing height, or tilted exactly
    ``fall_tilt``, is still up ("below", "past"); a hair further, it is down."""
    layout, kin, params = standing
    up = np.zeros((1, 6), dtype=bool)
    low = copied(kin)
    low.xpos[0, layout.torso, 2] = params.fall_height * layout.stand
    assert not layout.fallen(low, up)[0]
    low.xpos[0, layout.torso, 2] = np.nextafter(params.fall_height * layout.stand, 0.0)
    assert layout.fallen(low, up)[0]
    tilt = params.fall_tilt
    assert not layout.fallen(pitched(kin, layout.torso, tilt, layout.stand), up)[0]
    assert layout.fallen(pitched(kin, layout.torso, tilt + 1e-9, layout.stand), up)[0]


def test_divergence_flags_each_bad_robot_alone_and_says_why():
    """Of four robots, one sane, one with a NaN, one a joint at ``ABSURD_SPEED``, one torso at
    ``ABSURD_HEIGHTS`` standing heights: the three bad ones diverge, each for its own reason."""
    robot = PhysicsRobotBatch(HexapodModel(HexapodConfig(zones=3, init="BCBCBC")), 4)
    robot.reset(np.random.default_rng(0))
    sim = robot.simulation
    layout = sim.layout
    qpos, qvel = sim.qpos.copy(), sim.qvel.copy()
    kin = copied(sim.kinematics)
    qpos[1, layout.leg_qpos[0, 0]] = np.nan
    qvel[2, 0] = -ABSURD_SPEED
    kin.xpos[3, layout.torso, 2] = ABSURD_HEIGHTS * layout.stand
    assert layout.divergence(qpos, qvel, kin).tolist() == [False, True, True, True]
    assert layout.why(qpos[1], qvel[1]) == "NaN or infinity in the state"
    assert layout.why(qpos[0], np.where(np.arange(qvel.shape[1]) == 1, np.inf, qvel[0])) == (
        "NaN or infinity in the state"
    )
    assert layout.why(qpos[2], qvel[2]) == "a joint faster than 1000 (m/s or rad/s)"
    assert (
        layout.why(qpos[3], qvel[3]) == "the torso more than 20 standing heights from the surface"
    )
    below = np.nextafter(ABSURD_SPEED, 0.0)
    qvel[2, 0] = below
    kin.xpos[3, layout.torso, 2] = -np.nextafter(ABSURD_HEIGHTS * layout.stand, 0.0)
    assert layout.divergence(qpos, qvel, kin).tolist() == [False, True, False, False]


@pytest.mark.parametrize(("rig", "sign"), [("treadmill", -1.0), ("ground", 1.0)])
def test_the_odometer_reads_metres_walked_forward(rig, sign):
    """The belt run back 0.25 m, or the torso moved 0.25 m forward on the ground: 0.25 m."""
    model = HexapodModel(HexapodConfig(zones=3, init="BCBCBC"))
    robot = PhysicsRobotBatch(model, 1, params=PhysicsParams(rig=rig))
    layout = robot.simulation.layout
    qpos = robot.simulation.qpos.copy()
    qpos[0, layout.odometer_qpos] += sign * 0.25
    assert layout.position(qpos)[0] - layout.position(robot.simulation.qpos)[0] == pytest.approx(
        0.25
    )


@pytest.mark.parametrize("rig", ["treadmill", "ground"])
def test_the_torso_reading_is_its_height_attitude_and_signed_velocities(rig):
    """After a step of walking, the reading's velocities are the torso's: on the treadmill the
    forward velocity is the belt's, reversed, with heave, roll and pitch, and no sideways motion
    or yaw (the rig has neither); on the ground the free joint's six velocities."""
    model = HexapodModel(HexapodConfig(zones=3, init="BCBCBC"))
    robot = PhysicsRobotBatch(model, 1, PhysicsParams(rig=rig))
    rng = np.random.default_rng(0)
    robot.reset(rng)
    robot.step(np.ones((1, 6), dtype=np.int64), rng)
    sim = robot.simulation
    reading = robot.layout.torso_reading(sim.qvel, sim.kinematics)[0]
    by_name = dict(zip(TORSO_READING, reading, strict=True))
    assert by_name["height"] == sim.kinematics.xpos[0, robot.layout.torso, 2]
    np.testing.assert_array_equal(reading[1:4], sim.kinematics.xmat[0, robot.layout.torso, 6:9])

    def velocity(joint: str, axis: int = 0) -> float:
        return float(sim.qvel[0, sim.mj_model.joint(joint).dofadr[0] + axis])

    if rig == "treadmill":
        expected = [
            -velocity("belt"),
            0.0,
            velocity("heave"),
            velocity("roll"),
            velocity("pitch"),
            0,
        ]
    else:
        expected = [velocity("root", axis) for axis in range(6)]
    np.testing.assert_array_equal(reading[4:], expected)
    assert np.count_nonzero(reading[4:]) == (4 if rig == "treadmill" else 6)


def test_every_leg_servo_has_the_range_the_layout_reports():
    robot = PhysicsRobotBatch(HexapodModel(HexapodConfig(zones=3)), 1)
    layout, mj_model = robot.layout, robot.simulation.mj_model
    ranges = mj_model.actuator_ctrlrange[layout.leg_actuators]  # [n_legs, 2 servos, (low, high)]
    assert (ranges == layout.servo_range).all()
    swing, lift = layout.servo_range
    assert swing[0] < 0 < swing[1] and lift[0] <= 0 < lift[1]


def test_leg_velocities_are_each_legs_swing_and_lift_joint_velocities():
    model = HexapodModel(HexapodConfig(zones=3, init="BCBCBC"))
    robot = PhysicsRobotBatch(model, 2)
    rng = np.random.default_rng(0)
    robot.reset(rng)
    robot.step(np.ones((2, 6), dtype=np.int64), rng)
    sim = robot.simulation
    dof = [[sim.mj_model.joint(f"{leg}_{h}").dofadr[0] for h in ("swing", "lift")]
           for leg in model.morphology.names]  # fmt: skip
    np.testing.assert_array_equal(robot.layout.leg_velocities(sim.qvel), sim.qvel[:, dof])
    assert np.count_nonzero(robot.layout.leg_velocities(sim.qvel)) > 0
