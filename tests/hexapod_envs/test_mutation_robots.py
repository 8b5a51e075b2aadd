"""What :class:`PhysicsRobotBatch` does that the body's other tests leave open: action failures
drawn as the kinematic batch draws them, reset noise drawn from the generator and held by the
servos, the clicks of a step measured across the belt's recentring, the step counters, the
render calls, ``step_one`` against ``step_joint``, and which batches draw random numbers."""

import numpy as np
import pytest

from hexapod_envs import HexapodConfig, HexapodModel
from hexapod_envs.physics import PhysicsParams, PhysicsRobotBatch
from hexapod_envs.simulator import FailureSampler


def make(**kwargs) -> HexapodModel:
    return HexapodModel(HexapodConfig(**{"zones": 3, "init": "BCBCBC", **kwargs}))


def copy_of(rng: np.random.Generator) -> np.random.Generator:
    twin = np.random.default_rng()
    twin.bit_generator.state = rng.bit_generator.state
    return twin


def test_the_actions_that_fail_are_those_the_kinematic_failure_sampler_draws():
    """With ``p_fail``, each step draws one failure mask per robot from ``rng`` (as the kinematic
    batch does) and a failed leg stays: every robot that stays up is measured where the model's
    step with those failures sends it."""
    model = make(p_fail=0.5)
    robots, sampler = PhysicsRobotBatch(model, 6), FailureSampler(model.n_legs, 0.5)
    rng = np.random.default_rng(5)
    robots.reset(rng)
    actions = np.random.default_rng(9).integers(0, 2, (6, 6, 6))
    failed = compared = 0
    for step in actions:
        zones, reference = robots.zones, copy_of(rng)
        fail = sampler.bits(sampler.draw(reference, robots.n))
        up = ~robots.step(step, rng).fallen
        expected, _, _ = model.step(zones, step, fail)
        np.testing.assert_array_equal(robots.zones[up], expected[up])
        assert rng.random() == reference.random()  # nothing else drawn
        failed, compared = failed + fail[up].sum(), compared + up.sum()
    assert failed >= 20 and compared >= 24  # not vacuous


def test_every_action_failing_holds_every_leg_where_it_is():
    moved = PhysicsRobotBatch(make(), 1)
    held = PhysicsRobotBatch(make(p_fail=1.0), 1)
    rng = np.random.default_rng(0)
    for robots in (moved, held):
        robots.reset(rng)
        robots.step(np.ones((1, 6), dtype=np.int64), rng)  # every leg moves on, unless it fails
    assert held.zones.tolist() == [list(make().parse_init("BCBCBC"))]
    assert moved.zones.tolist() != held.zones.tolist()


@pytest.mark.parametrize(
    ("config", "params", "init", "draws"),
    [
        ({}, {}, None, False),
        ({}, {}, "random", True),
        ({"p_fail": 0.1}, {}, None, True),
        ({}, {"reset_noise_scale": 0.01}, None, True),
    ],
)
def test_a_batch_draws_random_numbers_only_when_something_is_random(config, params, init, draws):
    """``draws_random`` says whether a reset with ``init`` and a step take numbers from ``rng``,
    and they do exactly then."""
    robots = PhysicsRobotBatch(make(**config), 2, PhysicsParams(**params))
    assert robots.draws_random(init) is draws
    rng = np.random.default_rng(3)
    reference = copy_of(rng)
    robots.reset(rng, init)
    robots.step(np.ones((2, 6), dtype=np.int64), rng)
    assert (rng.random() != reference.random()) is draws


def test_reset_noise_is_drawn_per_joint_from_the_generator_and_held_by_the_servos():
    """``reset_noise_scale`` adds a uniform draw in ``[-scale, scale]`` to every joint's start
    angle, ``rng.uniform(-scale, scale, (n, n_legs, 2))``; the robots settle holding it (the
    settling itself moves a joint by about 0.02 rad)."""
    model, noise = make(), 0.05
    robots = PhysicsRobotBatch(model, 3, PhysicsParams(reset_noise_scale=noise))
    rng = np.random.default_rng(1)
    drawn = copy_of(rng).uniform(-noise, noise, (3, 6, 2))
    robots.reset(rng)
    start = robots.postures.table[np.broadcast_to(model.parse_init("BCBCBC"), (3, 6))]
    moved = robots.layout.leg_angles(robots.simulation.qpos) - start
    assert np.corrcoef(moved.ravel(), drawn.ravel())[0, 1] > 0.9
    assert np.abs(moved - drawn).max() < 0.03


def test_the_clicks_of_a_step_are_the_odometers_advance_across_the_belts_recentring():
    """Each step's clicks are the odometer's advance in that step, the belt's recentring by whole
    metres aside (the belt starts a step where the last one left it, not at zero)."""
    robots = PhysicsRobotBatch(make(), 2)
    rng = np.random.default_rng(0)
    robots.reset(rng)
    starts = []
    for _ in range(8):
        before = robots.layout.position(robots.simulation.qpos)
        clicks = robots.step(np.ones((2, 6), dtype=np.int64), rng).clicks
        advance = robots.layout.position(robots.simulation.qpos) - before
        advance = (advance + 0.5) % 1.0 - 0.5  # less any whole metres the recentring moved
        np.testing.assert_allclose(clicks, advance * robots.clicks_per_metre, atol=1e-9)
        starts.append(before)
    assert np.abs(starts).max() > 0.01 and np.abs(clicks).max() > 1.0  # not vacuous


def test_steps_count_decisions_as_integers_per_robot_and_restart_at_reset():
    robots = PhysicsRobotBatch(make(), 2)
    rng = np.random.default_rng(0)
    robots.reset(rng)
    for _ in range(3):
        robots.step(np.ones((2, 6), dtype=np.int64), rng)
    assert robots.steps.dtype == np.int64 and robots.steps.tolist() == [3, 3]
    robots.reset(rng, mask=np.array([True, False]))
    assert robots.steps.tolist() == [0, 3]


@pytest.mark.parametrize("face", ["step", "step_joint"])
def test_a_step_calls_on_frame_frames_times_once_by_default(face):
    robots = PhysicsRobotBatch(make(), 1)
    rng = np.random.default_rng(0)
    robots.reset(rng)
    action = np.ones((1, 6), dtype=np.int64) if face == "step" else np.array([63])
    calls = []
    getattr(robots, face)(action, rng, on_frame=lambda: calls.append(1))
    assert len(calls) == 1
    getattr(robots, face)(action, rng, on_frame=lambda: calls.append(1), frames=3)
    assert len(calls) == 4


def test_step_one_is_step_joint_on_a_batch_of_one_falls_included():
    one, joint = PhysicsRobotBatch(make(), 1), PhysicsRobotBatch(make(), 1)
    rng = np.random.default_rng(0)
    for robots in (one, joint):
        robots.reset(rng, "AAAAAA")  # every leg lifted: staying falls
    outcomes = []
    for action in (0, 63, 0):
        reward, clicks, fallen = one.step_one(action, rng)
        outcome = joint.step_joint(np.array([action]), rng)
        assert (reward, clicks, fallen) == (outcome.reward[0], outcome.clicks[0], outcome.fallen[0])
        assert type(fallen) is bool and type(reward) is float
        outcomes.append(fallen)
    assert outcomes[0]


@pytest.mark.parametrize("n", [0, -1])
def test_a_batch_of_no_robots_is_refused(n):
    with pytest.raises(ValueError, match=r"^n: "):
        PhysicsRobotBatch(make(), n)


def test_the_threads_asked_for_are_the_threads_used(monkeypatch):
    monkeypatch.setenv("OMP_NUM_THREADS", "1")  # the default would be one thread
    assert PhysicsRobotBatch(make(), 3, n_threads=2).simulation.batch.nthread == 2


@pytest.mark.parametrize(("lift", "falls"), [(0.45, False), (0.5, False), (0.55, True)])
def test_a_held_target_lifts_a_foot_above_half_the_lift_angle_and_leaning_on_it_falls(lift, falls):
    """The continuous path's fall: a robot standing on every foot holds its posture for two
    substeps, but for leg 2's lift target at ``lift`` times ``lift_angle``; its slow lift servo
    (``lift_timeconst`` 0.5 s) keeps the foot pressed on the belt, which is a fall once the target
    means it to be in the air (strictly above half ``lift_angle``). The reward is the clicks,
    less ``nstep / frame_skip`` of the penalty on a fall."""
    model = make()
    robots = PhysicsRobotBatch(model, 1, PhysicsParams(lift_timeconst=0.5))
    robots.reset(np.random.default_rng(0))
    targets = robots.layout.leg_angles(robots.simulation.qpos).copy()
    targets[0, 2, 1] = lift * robots.params.lift_angle  # [n, leg, (swing, lift)]
    outcome = robots.hold_targets(targets, 2)
    assert outcome.fallen.tolist() == [falls]
    share = 2 / robots.params.frame_skip
    assert outcome.reward[0] == pytest.approx(outcome.clicks[0] - falls * share * model.fall_clicks)
    assert robots.steps.tolist() == [1]
