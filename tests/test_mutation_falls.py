"""The body's fall test, clause by clause, on a real standing robot's kinematics: each clause of
:meth:`BodyLayout.fallen` decides a case that no other clause does."""

import math

import numpy as np
import pytest

from hexapod_envs import HexapodConfig, HexapodModel
from hexapod_envs.physics import PhysicsRobotBatch
from hexapod_envs.physics.layout import Kinematics


@pytest.fixture(scope="module")
def standing():
    """A robot settled with every foot on the belt (zones ``BCBCBC``): its layout and a copy of
    its kinematics."""
    robot = PhysicsRobotBatch(HexapodModel(HexapodConfig(zones=3, init="BCBCBC")), 1)
    robot.reset(np.random.default_rng(0))
    sim = robot.simulation
    kin = Kinematics.of(lambda name: getattr(sim.kinematics, name).copy())
    return sim.layout, kin, sim.params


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
    raised = Kinematics.of(lambda name: getattr(kin, name).copy())
    foot = layout.feet[0]
    raised.geom_xpos[0, foot, 2] += 2 * params.touch_margin
    lifted = np.zeros((1, 6), dtype=bool)
    lifted[0, 0] = True
    assert not layout.fallen(raised, lifted)[0]


def pitched(kin: Kinematics, torso: int, angle: float, height: float) -> Kinematics:
    """``kin`` with the torso's centre at ``height``, pitched nose down by ``angle`` (rad)."""
    out = Kinematics.of(lambda name: getattr(kin, name).copy())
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
