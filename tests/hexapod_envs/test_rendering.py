"""Rendering: the gait diagram (text) for known trajectories, the live terminal view, and the numpy
top view."""

import itertools

import numpy as np
import pytest

from hexapod_envs import FOUR_ZONES, THREE_ZONES, cruse_v0, kafka_v0, parallel, rendering
from hexapod_envs.rendering import TopView, gait_diagram

LEGS = ["L1", "L2", "L3", "R1", "R2", "R3"]
TRIPOD = ["CACACA", "CBCBCB", "ACACAC", "BCBCBC"]


def walk(env, columns):
    """Step a cyclic-basis env through the joint zone strings ``columns``."""
    for column in columns:
        goal = env.model.discretization.parse(column, env.model.n_legs)
        env.step(dict(zip(env.agents, (goal != env.state()).astype(int).tolist(), strict=True)))


def test_ansi_gait_diagram_of_the_kafka_tripod():
    env = kafka_v0.parallel_env(render_mode="ansi")
    env.reset(seed=0)
    assert env.render() == "\n".join(
        ["L1 B", "L2 C", "L3 B", "R1 C", "R2 B", "R3 C", "odometer 0.0 clicks"]
    )
    walk(env, TRIPOD)
    expected = """\
L1 BCCAB
L2 CABCC
L3 BCCAB
R1 CABCC
R2 BCCAB
R3 CABCC
odometer 24.0 clicks"""
    assert env.render() == expected
    env.reset(seed=0)  # the history starts again at reset
    assert env.render().splitlines()[0] == "L1 B"


def test_ansi_gait_diagram_marks_falls():
    env = kafka_v0.parallel_env(render_mode="ansi", init="CACACA")
    env.reset(seed=0)
    walk(env, ["ABABAB", "ABABAB"])  # every stance foot lifts: a fall; then standing on B feet
    assert env.render() == "\n".join(
        [
            "L1   CAA",
            "L2   ABB",
            "L3   CAA",
            "R1   ABB",
            "R2   CAA",
            "R3   ABB",
            "fall .X.",
            "odometer 0.0 clicks",
        ]
    )


def test_gait_diagram_of_the_four_zone_tripod():
    first, second = "ABDDCC", "DCCABD"
    history = np.array(
        [
            [
                FOUR_ZONES.index((first if leg in ("L1", "R2", "L3") else second)[t % 6])
                for leg in LEGS
            ]
            for t in range(7)
        ]
    )
    assert gait_diagram(FOUR_ZONES, LEGS, history) == "\n".join(
        [
            "L1 ABDDCCA",
            "L2 DCCABDD",
            "L3 ABDDCCA",
            "R1 DCCABDD",
            "R2 ABDDCCA",
            "R3 DCCABDD",
        ]
    )


@pytest.mark.parametrize(
    "history",
    [
        np.zeros((3, 5), dtype=int),
        np.zeros(6, dtype=int),
        np.full((2, 6), 3),
        np.full((2, 6), 1.7),
        np.ones((2, 6), dtype=bool),
    ],
    ids=["wrong-legs", "1d", "zone-out-of-range", "floats", "bools"],
)
def test_gait_diagram_rejects_bad_history(history):
    with pytest.raises(ValueError, match="history"):
        gait_diagram(THREE_ZONES, LEGS, history)


def test_gait_diagram_and_policy_gait_reject_bad_flags_and_policies():
    history = np.ones((3, 6), dtype=int)
    with pytest.raises(ValueError, match=r"fallen: expected one flag per column \(3\)"):
        gait_diagram(THREE_ZONES, LEGS, history, fallen=np.array([True, False]))
    model = kafka_v0.parallel_env().model
    policy = np.zeros(model.n_states, dtype=int)
    assert rendering.policy_gait(model, policy, "BCBCBC", 2).startswith("L1 BBB")
    for bad, option in [(policy[:-1], "policy"), (policy + 0.5, "policy"), (policy - 1, "policy")]:
        with pytest.raises(ValueError, match=f"^{option}:"):
            rendering.policy_gait(model, bad, "BCBCBC", 2)
    with pytest.raises(ValueError, match=r"^steps:"):
        rendering.policy_gait(model, policy, "BCBCBC", -1)


def test_human_prints_the_diagram_live_and_returns_none(capsys, monkeypatch):
    monkeypatch.setenv("COLUMNS", "200")
    human = kafka_v0.parallel_env(render_mode="human")
    ansi = kafka_v0.parallel_env(render_mode="ansi")
    for env in (human, ansi):
        env.reset(seed=0)
        walk(env, TRIPOD[:2])
    frames = capsys.readouterr().out
    assert frames.endswith(ansi.render() + "\n")  # a frame at reset and per step
    assert frames.count("odometer") == 3
    assert human.render() is None
    assert capsys.readouterr().out == ansi.render() + "\n"


def test_human_shows_the_latest_steps_that_fit_the_terminal(capsys, monkeypatch):
    monkeypatch.setenv("COLUMNS", "20")  # 20 - len("fall") - 1 = 15 columns of zones
    env = kafka_v0.parallel_env(render_mode="human", max_cycles=40)
    env.reset(seed=0)
    walk(env, TRIPOD * 5)
    capsys.readouterr()
    env.render()
    rows = capsys.readouterr().out.splitlines()
    assert rows[0] == "L1 " + ("BCCA" * 6)[:21][-15:]  # the last 15 of 21 columns
    assert [len(row) for row in rows[:6]] == [18] * 6


def test_render_without_mode_warns_and_before_reset_raises():
    env = parallel.parallel_env()
    env.reset(seed=0)
    with pytest.warns(UserWarning, match="render_mode"):
        assert env.render() is None
    with pytest.raises(RuntimeError, match="reset"):
        parallel.parallel_env(render_mode="ansi").render()


def test_rgb_array_is_an_image_that_follows_the_robot():
    env = kafka_v0.parallel_env(render_mode="rgb_array", max_cycles=50)
    env.reset(seed=0)
    frames = [env.render()]
    for column in TRIPOD:
        walk(env, [column])
        frames.append(env.render())
    for frame in frames:
        assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3
        assert frame.shape == frames[0].shape
    for a, b in itertools.pairwise(frames):
        assert not np.array_equal(a, b)
    env.reset(seed=0)
    assert np.array_equal(env.render(), frames[0])  # a function of the state alone


def _has_colour(frame: np.ndarray, colour: tuple[int, int, int]) -> bool:
    return bool(np.all(frame == colour, axis=-1).any())


def test_rgb_array_shows_stance_feet_support_and_falls():
    env = parallel.parallel_env(render_mode="rgb_array", init="CACACA", basis="goto")
    env.reset(seed=0)
    before = env.render()
    assert _has_colour(before, rendering._STANCE) and _has_colour(before, rendering._STABLE)
    assert not _has_colour(before, rendering._BODY_FALLEN)
    env.step(dict.fromkeys(LEGS, 0))  # go to A: every foot in the air, a fall, no support
    after = env.render()
    assert _has_colour(after, rendering._BODY_FALLEN)
    assert not _has_colour(after, rendering._STANCE) and not _has_colour(after, rendering._STABLE)


@pytest.mark.parametrize("n_pairs", [2, 3, 4])
def test_top_view_grows_with_the_body(n_pairs):
    env = parallel.parallel_env(n_pairs=n_pairs, zones=4, render_mode="rgb_array")
    env.reset(seed=0)
    view = TopView(env.model)
    assert env.render().shape == (view.height, view.width, 3)
    assert view.height == TopView(cruse_v0.parallel_env().model).height + (n_pairs - 3) * 60
