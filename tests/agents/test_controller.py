"""The lookup-table controller: acting, the hexapod analysis adapters, hand tripods, JSON files."""

from __future__ import annotations

import json

import numpy as np
import pytest
from matrix_games import CLIMBING, MatrixGameEnv

from agents.controller import LookupTableController, target_cycle, tripod_controller
from agents.layout import TableLayout
from hexapod_envs import cruse_v0, kafka_v0
from hexapod_envs.analysis import gaits, symmetry
from hexapod_envs.observations import observe


@pytest.fixture(scope="module")
def cruse():
    return cruse_v0.parallel_env()


@pytest.fixture(scope="module")
def kafka():
    return kafka_v0.parallel_env()


def random_controller(env, seed: int, share="roles") -> LookupTableController:
    layout = TableLayout.from_env(env, share)
    rng = np.random.default_rng(seed)
    tables = {
        key: rng.integers(0, layout.table_shape(key)[1], layout.table_shape(key)[0])
        for key in layout.tables
    }
    return LookupTableController(layout, tables)


def walk(env, controller, init, steps: int) -> np.ndarray:
    """The clicks walked at each of ``steps`` env steps from ``init`` under ``controller``."""
    observations, _ = env.reset(seed=0, options={"init": init})
    clicks = []
    for _ in range(steps):
        observations, _, _, _, infos = env.step(controller.act(observations))
        clicks.append(infos["L1"]["displacement"])
        assert not infos["L1"]["fallen"]
    return np.array(clicks)


@pytest.mark.parametrize(("obs_type", "share"), [("multidiscrete", "roles"), ("index", None)])
def test_act_agrees_with_the_joint_policy_in_every_joint_state(obs_type, share):
    env = cruse_v0.parallel_env(obs_type=obs_type)
    model = env.model
    controller = random_controller(env, seed=3, share=share)
    policy = controller.joint_policy(model)
    zones = model.decode_state(np.arange(model.n_states))
    seen = {a: observe(model, zones, i, obs_type) for i, a in enumerate(env.possible_agents)}
    acted = np.array(
        [
            [
                controller.act({a: seen[a][s] for a in env.possible_agents})[a]
                for a in env.possible_agents
            ]
            for s in range(model.n_states)
        ]
    )
    np.testing.assert_array_equal(model.decode_action(policy), acted)
    step_next, _, _ = model.step(zones, acted)
    np.testing.assert_array_equal(controller.successors(model), model.encode_state(step_next))


def test_hand_tripod_on_kafka_walks_the_tripod_at_six_clicks_per_step(kafka):
    model = kafka.model
    controller = tripod_controller(kafka)
    cycle = gaits.tripod_cycle(model)
    cycle_id, cycles = controller.attractors(model)
    start = model.encode_state(model.init)  # BCBCBC
    assert list(cycles[cycle_id[start]]) == sorted_cycle(cycle)
    assert gaits.classify_cycle(model, cycles[cycle_id[start]]).is_tripod
    clicks = walk(kafka_v0.parallel_env(max_cycles=40), controller, "BCBCBC", 40)
    assert clicks.mean() == pytest.approx(6.0)
    assert clicks[:4].sum() == pytest.approx(24.0)


def sorted_cycle(cycle: np.ndarray) -> list[int]:
    """A cycle rotated to start at its smallest state (as limit_cycles lists cycles)."""
    return list(np.roll(cycle, -int(np.argmin(cycle))))


def test_hand_tripod_on_cruse_reaches_the_tripod_and_walks_at_four_clicks_per_step(cruse):
    model = cruse.model
    controller = tripod_controller(cruse)
    cycle = gaits.tripod_cycle(model)
    reach = controller.reach_fraction(model)
    assert reach * model.n_states == 3100
    assert reach <= symmetry.symmetry_bound(model) == 4032 / 4096
    cycle_id, cycles = controller.attractors(model)
    tripod = [i for i, c in enumerate(cycles) if list(c) == sorted_cycle(cycle)]
    assert len(tripod) == 1
    assert np.mean(cycle_id == tripod[0]) == reach
    # from the start with the longest transient into the tripod, through the env
    next_state = controller.successors(model)
    on_cycle = np.isin(np.arange(model.n_states), cycle)
    depth = np.zeros(model.n_states, dtype=int)
    state = np.arange(model.n_states)
    for _ in range(64):
        depth += ~on_cycle[state]
        state = next_state[state]
    far = int(np.argmax(np.where(cycle_id == tripod[0], depth, -1)))
    init = model.discretization.format(model.decode_state(far))
    steps = int(depth[far])
    env = cruse_v0.parallel_env(max_cycles=steps + 60)
    observations, _ = env.reset(seed=0, options={"init": init})
    for _ in range(steps):
        observations, *_ = env.step(controller.act(observations))
    assert model.encode_state(env.state()) in cycle
    clicks = walk_on(env, controller, observations, 60)
    assert clicks.mean() == pytest.approx(4.0)


def walk_on(env, controller, observations, steps: int) -> np.ndarray:
    clicks = []
    for _ in range(steps):
        observations, _, _, _, infos = env.step(controller.act(observations))
        assert not infos["L1"]["fallen"]
        clicks.append(infos["L1"]["displacement"])
    return np.array(clicks)


def test_no_symmetric_state_reaches_the_tripod_under_mirrored_tables(cruse):
    model = cruse.model
    symmetric = symmetry.symmetric_states(model)
    assert symmetric.size == 64
    cycle = gaits.tripod_cycle(model)
    for controller in [tripod_controller(cruse), *(random_controller(cruse, s) for s in range(5))]:
        cycle_id, cycles = controller.attractors(model)
        for c in np.unique(cycle_id[symmetric]):
            assert not np.isin(cycles[c], cycle).any()


def test_gait_diagram_starts_at_init_and_has_a_row_per_leg(cruse):
    controller = tripod_controller(cruse)
    text = controller.gait_diagram(cruse.model, "ADADAD", 12)
    rows = text.splitlines()
    assert [r.split()[0] for r in rows[:6]] == list(cruse.possible_agents)
    assert "".join(r.split()[1][0] for r in rows[:6]) == "ADADAD"
    assert all(len(r.split()[1]) == 13 for r in rows[:6])
    assert rows[-1] == "odometer 48.0 clicks"  # two tripod periods of 24 clicks
    with pytest.raises(ValueError, match="init"):
        controller.gait_diagram(cruse.model, "random", 5)


def test_portrait_is_written(cruse, tmp_path):
    path = tripod_controller(cruse).portrait(cruse.model, tmp_path / "basin.png", size=3, dpi=40)
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_target_cycle_forms_and_errors(cruse):
    model = cruse.model
    tripod = gaits.tripod_cycle(model)
    strings = [model.discretization.format(z) for z in model.decode_state(tripod)]
    np.testing.assert_array_equal(target_cycle(model, strings), tripod)
    np.testing.assert_array_equal(target_cycle(model, list(tripod)), tripod)
    for bad in ["wave", [], [0, 0], [model.n_states], [1.5], ["ADADA"]]:
        with pytest.raises(ValueError, match="target"):
            target_cycle(model, bad)


def test_from_cycle_errors(cruse):
    with pytest.raises(ValueError, match="no basis behaviour"):
        LookupTableController.from_cycle(cruse, ["AAAAAA", "DAAAAA"])  # A -> D skips B
    # in a symmetric state L1 and R1 see the same thing but would have to act differently
    with pytest.raises(ValueError, match="two actions"):
        LookupTableController.from_cycle(cruse, ["AAAAAA", "BAAAAA", "DAAAAA", "CAAAAA"])
    with pytest.raises(ValueError, match="hexapod env"):
        LookupTableController.from_cycle(MatrixGameEnv(CLIMBING), "tripod")


def test_controller_of_one_robot_refuses_another_model(cruse, kafka):
    controller = tripod_controller(cruse)
    with pytest.raises(ValueError, match="model"):
        controller.successors(kafka.model)


@pytest.mark.parametrize("make", [cruse_v0.parallel_env, kafka_v0.parallel_env])
def test_json_round_trip_gives_identical_actions(make, tmp_path):
    env = make()
    controller = random_controller(env, seed=7)
    path = tmp_path / "controller.json"
    controller.save(path)
    loaded = LookupTableController.load(path, env)
    for key in controller.tables:
        np.testing.assert_array_equal(loaded.tables[key], controller.tables[key])
    np.testing.assert_array_equal(
        loaded.joint_policy(env.model), controller.joint_policy(env.model)
    )
    observations, _ = env.reset(seed=1)
    while env.agents:
        actions = controller.act(observations)
        assert loaded.act(observations) == actions
        observations, *_ = env.step(actions)


def test_load_refuses_other_formats(cruse, tmp_path):
    path = tmp_path / "other.json"
    path.write_text(json.dumps({"format": "something else", "version": 1}))
    with pytest.raises(ValueError, match="format version"):
        LookupTableController.load(path, cruse)


def test_controller_on_a_generic_env(tmp_path):
    env = MatrixGameEnv(CLIMBING, rounds=3, observation="last")
    layout = TableLayout.from_env(env, {"agent_0": "shared", "agent_1": "shared"})
    n_obs, n_actions = layout.table_shape("shared")
    table = np.arange(n_obs) % n_actions
    controller = LookupTableController(layout, {"shared": table})
    path = tmp_path / "game.json"
    controller.save(path)
    loaded = LookupTableController.load(path, env)
    observations, _ = env.reset(seed=0)
    while env.agents:
        actions = controller.act(observations)
        assert loaded.act(observations) == actions
        for agent, obs in observations.items():
            assert actions[agent] == table[layout.observations[agent].index(obs)]
        observations, *_ = env.step(actions)
    with pytest.raises(ValueError, match="hexapod env"):
        tripod_controller(env)


def saved_tripod(tmp_path, **options) -> tuple[dict, object]:
    """A Kafka tripod controller's saved data (and its env)."""
    env = kafka_v0.parallel_env(**options)
    path = tmp_path / "tripod.json"
    tripod_controller(env).save(path)
    return json.loads(path.read_text()), env


def test_a_controller_records_its_variant_and_refuses_another(tmp_path):
    data, env = saved_tripod(tmp_path)
    assert data["version"] == 2
    assert data["variant"] == env.config.variant  # legs, zones, basis, coupling, obs_type
    assert data["variant"]["basis"] == "cyclic" and data["variant"]["n_pairs"] == 3
    path = tmp_path / "tripod.json"
    # the same table shapes, another meaning: refused, naming both variants
    for options, differs in [
        ({"basis": "goto", "zones": 4}, "basis"),
        ({"obs_type": "index"}, "index"),
    ]:
        other = (
            cruse_v0.parallel_env(**options)
            if "zones" in options
            else kafka_v0.parallel_env(**options)
        )
        with pytest.raises(
            ValueError, match=rf"tripod.json: made for the variant .*not for the env's .*{differs}"
        ):
            LookupTableController.load(path, other)
    # other options of the env (its dynamics, its start) do not change what the tables mean
    LookupTableController.load(path, kafka_v0.parallel_env(p_fail=0.3, init="random"))


def test_a_version_1_file_has_no_variant_and_loads_by_its_table_sizes(tmp_path):
    data, env = saved_tripod(tmp_path)
    del data["variant"]
    path = tmp_path / "v1.json"
    path.write_text(json.dumps({**data, "version": 1}))
    loaded = LookupTableController.load(path, env)
    np.testing.assert_array_equal(
        loaded.joint_policy(env.model), tripod_controller(env).joint_policy(env.model)
    )


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (
            lambda d: d["tables"]["front"].__setitem__(0, 1.9),
            r"tables\['front'\]: expected a list of integer actions",
        ),
        (
            lambda d: d["tables"]["front"].__setitem__(0, "0"),
            r"tables\['front'\]: expected a list of integer",
        ),
        (
            lambda d: d["tables"]["front"].__setitem__(0, True),
            r"tables\['front'\]: expected a list of integer",
        ),
        (lambda d: d["tables"]["front"].__setitem__(0, 2**70), r"tables\['front'\]"),
        (
            lambda d: d["tables"]["front"].__setitem__(0, 2),
            r"tables\['front'\]: expected integers in \[0, 2\)",
        ),
        (lambda d: d.__setitem__("tables", None), "tables: expected table key -> actions"),
        (lambda d: d.__setitem__("agents", None), "agents: expected a list"),
        (lambda d: d.__setitem__("groups", {"L1": 3}), "groups: expected"),
        (lambda d: d.pop("tables"), "missing 'tables'"),
        (lambda d: d["tables"].pop("rear"), "tables: expected keys"),
    ],
)
def test_every_malformed_controller_is_a_value_error_naming_the_file(tmp_path, change, message):
    data, env = saved_tripod(tmp_path)
    change(data)
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(data))
    with pytest.raises(ValueError, match=rf"bad.json: .*{message}"):
        LookupTableController.load(path, env)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("[1]", "not a controller file .expected a JSON object"),
        ("null", "not a controller file .expected a JSON object"),
        ('{"tables": null}', "not a controller file of format version 2"),
        (
            '{"format": "hexapod-gaits/lookup-table-controller", "version": 2, "agents"',
            "not a controller file .not JSON",
        ),
        ("\x00\xff binary", "not a controller file .not JSON"),
        ("", "not a controller file .not JSON"),
    ],
)
def test_a_file_that_is_no_controller_says_so(tmp_path, text, message):
    path = tmp_path / "bad.json"
    path.write_bytes(text.encode("latin-1"))
    with pytest.raises(ValueError, match=rf"bad.json: {message}"):
        LookupTableController.load(path, kafka_v0.parallel_env())
