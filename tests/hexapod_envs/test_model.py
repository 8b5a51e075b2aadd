"""Properties of the model over whole tables (docs/design.md §2): the one implementation of the
dynamics.

The compiled tables are checked against a reference written here from docs/design.md §2.4 alone
(with its own stability test: the origin is strictly inside the hull of the feet iff no angular
gap between feet, seen from the origin, reaches pi), against ``model.step`` in any batching, and
for the symmetries and bounds the design implies.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from hexapod_envs.config import HexapodConfig
from hexapod_envs.model import HexapodModel, JointTables
from hexapod_envs.morphology import Morphology
from hexapod_envs.simulator import RobotBatch
from hexapod_envs.stability import SupportPolygon

COMPILED = {
    "Kafka": {"zones": 3, "coupling": "full"},
    "Cruse": {"zones": 4, "coupling": "sparse"},
    "pairs2-3zones": {"n_pairs": 2, "zones": 3},
    "pairs2-4zones-goto": {"n_pairs": 2, "zones": 4, "basis": "goto"},
    "goto-3zones": {"zones": 3, "basis": "goto"},
    "Cruse-faults": {"zones": 4, "coupling": "sparse", "faults": {"L2": "stuck", "R3": "lifted"}},
    "Kafka-lifted": {"zones": 3, "faults": {"R1": "lifted"}},
}
LARGE = {
    "pairs4-3zones": {"n_pairs": 4, "zones": 3},
    "pairs4-4zones": {"n_pairs": 4, "zones": 4, "coupling": "sparse"},
    "goto-4zones": {"zones": 4, "basis": "goto", "faults": {"L1": "stuck"}},
    "pairs7-3zones-sparse": {"n_pairs": 7, "zones": 3, "coupling": "sparse"},
    "pairs8-4zones": {"n_pairs": 8, "zones": 4, "faults": {"R8": "lifted"}},
}
STROKE, CLICKS = 0.8, 12.0


def make(kwargs: dict) -> HexapodModel:
    return HexapodModel(HexapodConfig(**kwargs))


@pytest.fixture(scope="module", params=sorted(COMPILED))
def compiled(request) -> HexapodModel:
    return make(COMPILED[request.param])


def whole_table(model: HexapodModel) -> tuple[np.ndarray, np.ndarray]:
    """Every (joint state, joint action) pair as ``zones [S*A, L]`` and ``actions [S*A, L]``."""
    s, a = np.divmod(np.arange(model.n_states * model.n_joint_actions), model.n_joint_actions)
    return model.decode_state(s), model.decode_action(a)


def reference_support(n_pairs: int, codes: np.ndarray) -> np.ndarray:
    """docs/design.md §2.4's stability of supports ``codes [N, n_legs]`` (agent order; 0 not in
    stance, 1 foot in front, 2 foot behind): the origin is strictly inside the hull of the stance
    feet iff they number at least three and no angular gap between them, seen from the origin,
    reaches pi."""
    names = [f"{side}{k}" for side in "LR" for k in range(1, n_pairs + 1)]
    mount_x = np.array([(n_pairs + 1) / 2 - int(n[1:]) for n in names])
    mount_y = np.array([1.0 if n[0] == "L" else -1.0 for n in names])
    stance = codes > 0
    foot_x = mount_x + np.where(codes == 1, STROKE / 2, -STROKE / 2)
    angle = np.where(stance, np.arctan2(mount_y, foot_x), np.nan)
    angle = np.sort(angle, axis=1)  # NaN (not in stance) last
    count = stance.sum(axis=1)
    gaps = np.nan_to_num(np.diff(angle, axis=1), nan=0.0).max(axis=1, initial=0.0)
    last = np.take_along_axis(angle, np.maximum(count - 1, 0)[:, None], axis=1)[:, 0]
    wrap = angle[:, 0] + 2 * np.pi - last
    return (count >= 3) & (np.maximum(gaps, wrap) < np.pi - 1e-9)


def reference_step(model: HexapodModel, zones: np.ndarray, actions: np.ndarray):
    """docs/design.md §2.3-2.4, written independently of ``HexapodModel.step``."""
    config = model.config
    n_pairs, n_zones = config.n_pairs, model.n_zones
    feet = model.discretization.feet
    if config.basis == "cyclic":
        nxt = np.where(actions == 1, (zones + 1) % n_zones, zones)
    else:
        nxt = actions.copy()
    names = [f"{side}{k}" for side in "LR" for k in range(1, n_pairs + 1)]
    for leg, fault in config.faults.items():
        j = names.index(leg)
        nxt[:, j] = zones[:, j] if fault == "stuck" else feet.index(None)
    ground = np.array([f is not None for f in feet])
    offset = np.array([{"front": STROKE / 2, "back": -STROKE / 2, None: 0.0}[f] for f in feet])
    code = np.array([{"front": 1, "back": 2, None: 0}[f] for f in feet])
    stance = ground[zones] & ground[nxt]
    stable = reference_support(n_pairs, code[zones] * stance)
    stable &= reference_support(n_pairs, code[nxt] * stance)
    dx = np.where(stance, offset[nxt] - offset[zones], 0.0)
    d = np.where(stable, -dx.sum(axis=1) / np.maximum(stance.sum(axis=1), 1), 0.0)
    return nxt, d / STROKE * config.clicks_per_stroke, ~stable, stance


def test_tables_match_the_reference_physics(compiled):
    model = compiled
    zones, actions = whole_table(model)
    nxt, clicks, fallen, _ = reference_step(model, zones, actions)
    tables = model.tables
    shape = tables.next_state.shape
    np.testing.assert_array_equal(tables.next_state, model.encode_state(nxt).reshape(shape))
    np.testing.assert_array_equal(tables.fallen, fallen.reshape(shape))
    np.testing.assert_allclose(tables.clicks, clicks.reshape(shape), atol=1e-5)


def test_step_equals_tables_in_any_batching(compiled):
    model = compiled
    rng = np.random.default_rng(0)
    zones, actions = whole_table(model)
    order = rng.permutation(len(zones))
    tables = model.tables
    s, a = np.divmod(order, model.n_joint_actions)
    cuts = np.sort(rng.choice(np.arange(1, len(order)), size=50, replace=False))
    for chunk in np.split(np.arange(len(order)), cuts):  # batches of uneven sizes, shuffled
        nxt, strokes, fallen = model.step(zones[order[chunk]], actions[order[chunk]])
        np.testing.assert_array_equal(
            model.encode_state(nxt), tables.next_state[s[chunk], a[chunk]]
        )
        np.testing.assert_array_equal(fallen, tables.fallen[s[chunk], a[chunk]])
        np.testing.assert_array_equal(model.clicks(strokes), tables.clicks[s[chunk], a[chunk]])


@pytest.mark.parametrize("name", sorted(LARGE))
def test_large_variants_step_like_the_reference_and_refuse_tables(name):
    model = make(LARGE[name])
    assert not model.compilable
    with pytest.raises(ValueError, match="joint states x"):
        _ = model.tables
    rng = np.random.default_rng(1)
    zones = model.hold_lifted(rng.integers(0, model.n_zones, size=(50_000, model.n_legs)))
    actions = rng.integers(0, model.n_actions, size=zones.shape)
    nxt, strokes, fallen = model.step(zones, actions)
    ref_next, ref_clicks, ref_fallen, _ = reference_step(model, zones, actions)
    np.testing.assert_array_equal(nxt, ref_next)
    np.testing.assert_array_equal(fallen, ref_fallen)
    np.testing.assert_allclose(model.clicks(strokes), ref_clicks, atol=1e-9)
    assert np.all(np.abs(model.clicks(strokes)) <= CLICKS + 1e-9)


def test_tables_past_the_environments_limit_compile_in_blocks_as_the_step(monkeypatch):
    model = make({"n_pairs": 4, "zones": 3, "faults": {"R2": "stuck"}})  # 6561 x 256 entries
    tables = JointTables.compile(model)
    assert tables.next_state.dtype == np.uint16 and tables.outcome.dtype == np.uint8
    assert tables.nbytes < 3 * model.n_states * model.n_joint_actions + 1024
    rng = np.random.default_rng(2)
    s = rng.integers(0, model.n_states, 20_000)
    a = rng.integers(0, model.n_joint_actions, 20_000)
    nxt, clicks, fallen, _ = reference_step(model, model.decode_state(s), model.decode_action(a))
    np.testing.assert_array_equal(tables.next_state[s, a], model.encode_state(nxt))
    np.testing.assert_array_equal(tables.fallen[s, a], fallen)
    np.testing.assert_allclose(tables.clicks[s, a], clicks, atol=1e-9)
    kafka = make(COMPILED["Kafka"])
    monkeypatch.setattr("hexapod_envs.model.COMPILE_CHUNK", 1000)  # blocks of 15 states
    small = JointTables.compile(kafka)
    for name in ("next_state", "outcome", "outcome_clicks", "outcome_fallen"):
        np.testing.assert_array_equal(getattr(small, name), getattr(kafka.tables, name))


def mirrored_faults(faults: dict[str, str]) -> dict[str, str]:
    return {("R" if leg[0] == "L" else "L") + leg[1:]: fault for leg, fault in faults.items()}


def test_mirroring_a_state_and_action_mirrors_the_outcome(compiled):
    model = compiled
    twin = HexapodModel(replace(model.config, faults=mirrored_faults(model.config.faults)))
    mirror = model.morphology.mirror
    zones, actions = whole_table(model)
    s, a = model.encode_state(zones), model.encode_action(actions)
    ms, ma = model.encode_state(zones[:, mirror]), model.encode_action(actions[:, mirror])
    nxt = model.decode_state(model.tables.next_state[s, a])
    np.testing.assert_array_equal(
        twin.tables.next_state[ms, ma], model.encode_state(nxt[:, mirror])
    )
    np.testing.assert_array_equal(twin.tables.fallen[ms, ma], model.tables.fallen[s, a])
    np.testing.assert_allclose(twin.tables.clicks[ms, ma], model.tables.clicks[s, a], atol=1e-5)


def test_displacement_never_exceeds_one_stroke(compiled):
    clicks = compiled.tables.clicks
    assert np.all(np.abs(clicks) <= compiled.config.clicks_per_stroke + 1e-5)
    assert np.isclose(clicks.max(), compiled.config.clicks_per_stroke)  # one stroke is reachable


def test_fewer_than_three_stance_feet_always_falls(compiled):
    model = compiled
    zones, _ = whole_table(model)
    nxt = model.decode_state(model.tables.next_state.reshape(-1))
    stance = (model.ground[zones] & model.ground[nxt]).sum(axis=1)
    fallen = model.tables.fallen.reshape(-1)
    assert np.all(fallen[stance < 3])
    assert np.all(model.tables.clicks.reshape(-1)[fallen] == 0)
    assert not np.all(fallen[stance >= 3])  # some supports do stand


def test_faulty_legs_ignore_their_actions(compiled):
    model = compiled
    zones, _ = whole_table(model)
    nxt = model.decode_state(model.tables.next_state.reshape(-1))
    for leg, fault in model.config.faults.items():
        j = model.morphology.names.index(leg)
        if fault == "stuck":
            np.testing.assert_array_equal(nxt[:, j], zones[:, j])
        else:
            assert np.all(nxt[:, j] == model.discretization.first_airborne)


def test_lifted_legs_start_and_stay_in_the_air():
    model = make({"zones": 4, "faults": {"L3": "lifted"}, "init": "DDDDDD"})
    robots = RobotBatch(model, 64)
    rng = np.random.default_rng(2)
    for init in (None, "random", "CCCCCC"):
        robots.reset(rng, init=init)
        for _ in range(20):
            assert np.all(robots.zones[:, 2] == model.discretization.index("A"))
            robots.step(rng.integers(0, model.n_actions, size=robots.zones.shape), rng)


@pytest.mark.parametrize("basis", ["cyclic", "goto"])
def test_p_fail_one_never_changes_a_zone(basis):
    model = make({"zones": 4, "basis": basis, "p_fail": 1.0, "faults": {"R2": "lifted"}})
    robots = RobotBatch(model, 256)
    rng = np.random.default_rng(3)
    robots.reset(rng)
    start = robots.zones.copy()
    for _ in range(30):
        robots.step(rng.integers(0, model.n_actions, size=start.shape), rng)
        np.testing.assert_array_equal(robots.zones, start)


def support_code(model: HexapodModel, feet: dict[str, str]) -> int:
    codes = {"front": 1, "back": 2}
    return sum(codes[f] * 3 ** model.morphology.names.index(leg) for leg, f in feet.items())


def every_support(n_legs: int) -> np.ndarray:
    """``[3 ** n_legs, n_legs]``: every support's foot codes (row ``sum(code[j] * 3 ** j)``)."""
    return (np.arange(3**n_legs)[:, None] // 3 ** np.arange(n_legs)) % 3


def test_stability_table_spot_checks():
    model = make({})
    table = SupportPolygon(model.morphology.mounts).table
    assert table.shape == (3**6,)
    for tripod in (("L1", "R2", "L3"), ("R1", "L2", "R3")):
        for combo in np.ndindex(2, 2, 2):
            feet = {leg: ("front", "back")[c] for leg, c in zip(tripod, combo, strict=True)}
            assert table[support_code(model, feet)], feet
    names = model.morphology.names
    for i, first in enumerate(names):
        for second in names[i + 1 :]:
            for f1, f2 in np.ndindex(2, 2):
                feet = {first: ("front", "back")[f1], second: ("front", "back")[f2]}
                assert not table[support_code(model, feet)]
    one_side = {leg: "front" for leg in ("L1", "L2", "L3")}
    assert not table[support_code(model, one_side)]  # collinear feet: origin not strictly inside
    assert table[support_code(model, dict.fromkeys(names, "back"))]
    assert not table[0]


@pytest.mark.parametrize("n_pairs", range(2, 9))
def test_stability_is_the_reference_geometry(n_pairs):
    """Over every support up to 4 pairs, over random ones (every stance density) beyond."""
    n_legs = 2 * n_pairs
    if n_pairs <= 4:
        codes = every_support(n_legs)
    else:
        rng = np.random.default_rng(n_pairs)
        density = rng.random((20_000, 1))
        feet = rng.integers(1, 3, size=(20_000, n_legs))
        codes = np.where(rng.random((20_000, n_legs)) < density, feet, 0)
    holds = SupportPolygon(Morphology(n_pairs).mounts).holds(codes)
    np.testing.assert_array_equal(holds, reference_support(n_pairs, codes))
    assert 0.1 < holds.mean() < 0.9


@pytest.mark.parametrize("n_pairs", range(2, 7))
def test_per_step_stability_equals_the_table(n_pairs):
    mounts = Morphology(n_pairs).mounts
    table = SupportPolygon(mounts).table
    assert table.shape == (3 ** (2 * n_pairs),)
    codes = every_support(2 * n_pairs)
    for group_legs in (1, 2 * n_pairs - 1):  # a mask per leg; two groups
        per_step = SupportPolygon(mounts, group_legs)
        assert per_step.table is None
        np.testing.assert_array_equal(per_step.holds(codes), table)
        np.testing.assert_array_equal(per_step.holds(codes[:7].reshape(7, 1, -1)), table[:7, None])


def test_a_robot_of_one_group_keeps_only_its_bool_table():
    support = SupportPolygon(Morphology(6).mounts)
    assert support.table.dtype == bool and support.nbytes == 3**12  # a byte per support


def test_big_robots_keep_no_whole_support_table():
    for n_pairs in (7, 8):
        support = SupportPolygon(Morphology(n_pairs).mounts)
        assert support.table is None
        assert support.nbytes <= 2 * 8 * 3**8  # two groups of 8 legs at most, a word per support


def test_table_memory():
    assert make(COMPILED["Kafka"]).tables.nbytes < 512 * 1024
    assert make(COMPILED["Cruse"]).tables.nbytes < 2 * 1024 * 1024


def test_integer_odometer_rewards_are_integers_summing_to_the_reading():
    model = make({"zones": 4, "odometer": "integer", "slip_std": 0.3, "fall_penalty": 0.75})
    robots = RobotBatch(model, 128)
    rng = np.random.default_rng(4)
    robots.reset(rng)
    total = np.zeros(robots.n)
    for _ in range(200):
        out = robots.step(rng.integers(0, model.n_actions, size=robots.zones.shape), rng)
        distance = out.reward + model.fall_clicks * out.fallen
        np.testing.assert_array_equal(distance, np.round(distance))
        total += distance
    assert np.any(robots.odometer != np.floor(robots.odometer))  # fractions were carried over
    np.testing.assert_array_equal(total, np.floor(robots.odometer))


def test_slip_noise_preserves_the_mean():
    model = make({"zones": 3, "slip_std": 0.5})
    clean = make({"zones": 3})
    robots = RobotBatch(model, 50_000)
    rng = np.random.default_rng(5)
    robots.reset(rng)
    zones = robots.zones.copy()
    actions = rng.integers(0, model.n_actions, size=zones.shape)
    out = robots.step(actions, rng)
    s, a = clean.encode_state(zones), clean.encode_action(actions)
    expected = clean.tables.clicks[s, a].astype(np.float64)
    noise = out.clicks - expected
    assert abs(noise.mean()) < 5 * noise.std() / np.sqrt(noise.size)
    moving = expected != 0
    np.testing.assert_allclose((noise[moving] / expected[moving]).std(), 0.5, rtol=0.03)
    np.testing.assert_array_equal(out.clicks[~moving], 0.0)


BAD_OPTIONS = [
    ({"n_pairs": 1}, "n_pairs"),
    ({"n_pairs": 9}, "n_pairs"),
    ({"n_pairs": 3.0}, "n_pairs"),
    ({"n_pairs": True}, "n_pairs"),
    ({"zones": 5}, "zones"),
    ({"zones": 3.0}, "zones"),
    ({"zones": "3"}, "zones"),
    ({"zones": [3]}, "zones"),
    ({"zones": True}, "zones"),
    ({"basis": "linear"}, "basis"),
    ({"basis": 2}, "basis"),
    ({"coupling": "dense"}, "coupling"),
    ({"coupling": np.ones((6, 6), dtype=int)}, "coupling"),
    ({"coupling": np.ones((4, 4), dtype=bool)}, "coupling"),
    ({"coupling": ~np.eye(6, dtype=bool)}, "coupling"),
    ({"obs_type": "image"}, "obs_type"),
    ({"init": "BCBCB"}, "init"),
    ({"init": "BCBCBX"}, "init"),
    ({"init": [0, 1, 2, 0, 1, 3]}, "init"),
    ({"init": [0, 1, 2, 0, 1, -1]}, "init"),
    ({"init": np.zeros(6)}, "init"),
    ({"init": [True, 0, 1, 2, 0, 1]}, "init"),  # numpy would read True as 1
    ({"init": 5}, "init"),
    ({"p_fail": -0.1}, "p_fail"),
    ({"p_fail": 1.5}, "p_fail"),
    ({"p_fail": float("nan")}, "p_fail"),
    ({"p_fail": "0.1"}, "p_fail"),
    ({"p_fail": True}, "p_fail"),
    ({"faults": {"L2": "broken"}}, "faults"),
    ({"faults": {"L4": "stuck"}}, "faults"),
    ({"faults": ["L2"]}, "faults"),
    ({"fall_penalty": -1.0}, "fall_penalty"),
    ({"fall_penalty": float("inf")}, "fall_penalty"),
    ({"clicks_per_stroke": 0.0}, "clicks_per_stroke"),
    ({"clicks_per_stroke": -12}, "clicks_per_stroke"),
    ({"terminate_on_fall": 1}, "terminate_on_fall"),
    ({"terminate_on_fall": "yes"}, "terminate_on_fall"),
    ({"slip_std": -0.1}, "slip_std"),
    ({"slip_std": None}, "slip_std"),
    ({"odometer": "float"}, "odometer"),
]


@pytest.mark.parametrize(
    ("kwargs", "option"), BAD_OPTIONS, ids=lambda v: " ".join(repr(v).split())[:40]
)
def test_every_bad_option_is_named_in_the_error(kwargs, option):
    with pytest.raises(ValueError, match=rf"^{option}:"):
        make(kwargs)


def test_every_option_has_a_bad_value_tested():
    tested = {option for _, option in BAD_OPTIONS}
    assert tested == set(HexapodConfig.__dataclass_fields__)


@pytest.mark.parametrize("kwargs", [*COMPILED.values(), *LARGE.values()])
def test_the_joint_encodings_are_exact_bijections(kwargs):
    model = make(kwargs)
    for n, encode, decode in (
        (model.n_states, model.encode_state, model.decode_state),
        (model.n_joint_actions, model.encode_action, model.decode_action),
    ):
        every = np.arange(n) if n <= 1 << 22 else np.append(np.arange(0, n, n >> 16), n - 1)
        digits = decode(every)
        for dtype in (np.int64, np.uint8):  # any integer dtype
            encoded = encode(digits.astype(dtype))
            assert encoded.dtype == np.int64
            np.testing.assert_array_equal(encoded, every)
