"""Controllers exported for the robot: the generated C compiled and run on every joint state
against the Python controller, the JSON tables read back, the size limit, the command and its bad
input."""

from __future__ import annotations

import json
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from agents.c_export import FILES, HEADER, SOURCE, export_c, source_text
from agents.controller import LookupTableController, tripod_controller
from agents.export import JSON_FILE, MAX_EXPORT_ENTRIES, ExportedController, export_json
from agents.ga import GeneticAlgorithm
from agents.layout import TableLayout
from agents.q_learning import CooperativeQ
from benchmarks.cli import main
from hexapod_envs import cruse_v0, hexapod_gait_v0, kafka_v0
from hexapod_envs.basis import Basis
from hexapod_envs.observations import observe

CC = shutil.which("cc") or shutil.which("gcc")
needs_cc = pytest.mark.skipif(
    CC is None, reason="no system C compiler (cc or gcc) on PATH to compile the exported C with"
)
CFLAGS = ["-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic"]
DRIVER = r"""
#include <stdio.h>
#include "hexapod_controller.h"

/* Reads joint zones (HEXAPOD_N_LEGS numbers each) to the end of its input and prints the
   actions of hexapod_step for each; exits 1 if stepping in place (actions = zones) differs. */
int main(void)
{
    uint8_t zones[HEXAPOD_N_LEGS], actions[HEXAPOD_N_LEGS], in_place[HEXAPOD_N_LEGS];
    unsigned value;
    for (;;) {
        for (int leg = 0; leg < HEXAPOD_N_LEGS; ++leg) {
            if (scanf("%u", &value) != 1) {
                return 0;
            }
            zones[leg] = in_place[leg] = (uint8_t)value;
        }
        hexapod_step(zones, actions);
        hexapod_step(in_place, in_place);
        for (int leg = 0; leg < HEXAPOD_N_LEGS; ++leg) {
            if (in_place[leg] != actions[leg]) {
                return 1;
            }
            printf("%u%c", (unsigned)actions[leg], leg + 1 < HEXAPOD_N_LEGS ? ' ' : '\n');
        }
    }
}
"""


def random_controller(env, share) -> LookupTableController:
    """Tables of uniformly random actions: the better of a GA's first generation of two."""
    ga = GeneticAlgorithm(env, share=share, population_size=2, elitism=0, seed=0, fitness="speed")
    return ga.greedy_controller()


def zero_controller(env, share) -> LookupTableController:
    """Tables of action 0 (for a variant too large for the GA to score)."""
    layout = TableLayout.from_env(env, share)
    return LookupTableController(
        layout, {key: np.zeros(layout.table_shape(key)[0], dtype=np.int64) for key in layout.tables}
    )


def trained_q(env, share=None) -> LookupTableController:
    return CooperativeQ(env, share=share, seed=0).learn(env, steps=200).greedy_controller()


def evolved(env) -> LookupTableController:
    return GeneticAlgorithm(env, population_size=8, seed=0).learn(env, 2).greedy_controller()


CASES = {
    "Kafka unshared": (kafka_v0.parallel_env, {}, lambda env: random_controller(env, None)),
    "Kafka roles": (kafka_v0.parallel_env, {}, lambda env: random_controller(env, "roles")),
    "Kafka tripod": (kafka_v0.parallel_env, {}, tripod_controller),
    "Kafka cooperative_q": (kafka_v0.parallel_env, {}, trained_q),
    "Cruse unshared": (cruse_v0.parallel_env, {}, lambda env: random_controller(env, None)),
    "Cruse roles": (cruse_v0.parallel_env, {}, lambda env: random_controller(env, "roles")),
    "Cruse GA": (cruse_v0.parallel_env, {}, evolved),
    "2 pairs goto full, L2 stuck": (
        hexapod_gait_v0.parallel_env,
        {"n_pairs": 2, "zones": 4, "basis": "goto", "faults": {"L2": "stuck"}},
        lambda env: random_controller(env, None),
    ),
    "Cruse, a basis of one's own": (
        cruse_v0.parallel_env,
        {"basis": Basis("hop", [[0, 1, 2], [1, 2, 3], [2, 3, 0], [3, 0, 1]])},  # stay, +1, +2
        lambda env: random_controller(env, "roles"),
    ),
    "4 pairs sparse tripod": (
        hexapod_gait_v0.parallel_env,
        {"n_pairs": 4, "zones": 4, "coupling": "sparse"},
        tripod_controller,
    ),
}
PYTHON_ACT = ("Kafka unshared", "Cruse roles")
"""The cases whose C is also checked against ``act`` on the env's observations of every state."""


@pytest.fixture(scope="module", params=list(CASES))
def case(request):
    """``(name, env, controller, every joint state's zones [S, L])``."""
    make, options, controller = CASES[request.param]
    env = make(**options)
    model = env.model
    return request.param, env, controller(env), model.decode_state(np.arange(model.n_states))


def acted(env, controller, zones: np.ndarray) -> np.ndarray:
    """``[S, L]``: ``controller.act`` on the env's observations of each joint state."""
    model, agents = env.model, env.possible_agents
    seen = {a: observe(model, zones, i, env.model.config.obs_type) for i, a in enumerate(agents)}
    return np.array(
        [
            [controller.act({a: seen[a][s] for a in agents})[a] for a in agents]
            for s in range(len(zones))
        ]
    )


def run_c(directory: Path, zones: np.ndarray) -> np.ndarray:
    """Compile the exported C in ``directory`` with a driver and step it on every row of
    ``zones``."""
    (directory / "driver.c").write_text(DRIVER)
    binary = directory / "driver"
    compiled = subprocess.run(
        [CC, *CFLAGS, "-o", str(binary), str(directory / "driver.c"), str(directory / SOURCE)],
        capture_output=True,
        text=True,
    )
    assert compiled.returncode == 0, compiled.stderr
    lines = "\n".join(" ".join(map(str, row)) for row in zones.tolist())
    ran = subprocess.run([str(binary)], input=lines, capture_output=True, text=True, timeout=60)
    assert ran.returncode == 0, "hexapod_step in place differs from hexapod_step"
    return np.array([line.split() for line in ran.stdout.splitlines()], dtype=np.int64)


@needs_cc
def test_c_and_python_agree_on_every_joint_state(case, tmp_path):
    name, env, controller, zones = case
    model = env.model
    assert export_c(controller, model, tmp_path, "test") == [tmp_path / f for f in FILES]
    expected = model.decode_action(controller.joint_policy(model))
    if name in PYTHON_ACT:
        np.testing.assert_array_equal(acted(env, controller, zones), expected)
    np.testing.assert_array_equal(run_c(tmp_path, zones), expected)
    header = (tmp_path / HEADER).read_text()
    names, letters = model.morphology.names, model.discretization.names
    assert f"in agent order: {' '.join(names)}" in header
    for leg, reads in zip(names, model.neighbours, strict=True):
        assert f"{leg:<3} reads {' '.join(names[j] for j in reads)}\n" in header
    for i, letter in enumerate(letters):
        assert f"#define HEXAPOD_ZONE_{letter} {i}\n" in header
    last = {"cyclic": "HEXAPOD_ADVANCE 1", "goto": f"GOTO_{letters[-1]} "}
    assert last.get(model.behaviours.name, f"HEXAPOD_ACTION_{model.n_actions - 1} ") in header
    tables = (tmp_path / SOURCE).read_text().count("static const uint8_t")
    assert tables == len(controller.tables)  # shared tables are one array
    faults = model.config.faults
    assert ("L2 stuck: the leg ignores its action" in header) == ("L2" in faults)


def test_json_tables_read_back_give_the_same_actions(case, tmp_path):
    _, env, controller, zones = case
    model = env.model
    [path] = export_json(controller, model, tmp_path, "test")
    assert path == tmp_path / JSON_FILE
    loaded = ExportedController.load(path)
    np.testing.assert_array_equal(
        loaded.step(zones), model.decode_action(controller.joint_policy(model))
    )
    assert loaded.to_dict() == ExportedController.of(controller, model, "test").to_dict()
    data = json.loads(path.read_text())
    for i, leg in enumerate(data["legs"]):  # the lookup as another language would do it
        index = zones[:, leg["reads"]] @ np.array(leg["radix"])
        np.testing.assert_array_equal(
            np.array(data["tables"][leg["table"]])[index], loaded.step(zones)[:, i]
        )


BROKEN = {
    "not json": ("{", "not JSON"),
    "format": (lambda d: d.update(format="other"), "not an exported controller"),
    "missing": (lambda d: d.pop("legs"), "missing 'legs'"),
    "action": (lambda d: d["tables"]["front"].__setitem__(0, 2), "tables['front']"),
    "a boolean action": (lambda d: d["tables"]["front"].__setitem__(0, True), "tables['front']"),
    "a boolean read": (lambda d: d["legs"][1]["reads"].__setitem__(2, False), "legs[1].reads"),
    "radix": (lambda d: d["legs"][0].__setitem__("radix", [1, 4, 16]), "legs[0].radix"),
    "reads": (lambda d: d["legs"][1].__setitem__("reads", [0, 4, 1, 2]), "legs[1]"),
    "table": (lambda d: d["legs"][1].__setitem__("table", "front"), "legs[1].table"),
    "basis": (lambda d: d["variant"].__setitem__("next_zone", [[0, 5]] * 4), "basis 'cyclic'"),
}


@pytest.mark.parametrize("broken", list(BROKEN))
def test_a_malformed_json_export_is_refused_naming_what_is_wrong(broken, tmp_path):
    env = cruse_v0.parallel_env()
    [path] = export_json(tripod_controller(env), env.model, tmp_path)
    change, message = BROKEN[broken]
    if isinstance(change, str):
        path.write_text(change)
    else:
        data = json.loads(path.read_text())
        change(data)
        path.write_text(json.dumps(data))
    with pytest.raises(ValueError, match=f"{re.escape(str(path))}.*{re.escape(message)}"):
        ExportedController.load(path)


def test_exports_hold_at_most_max_export_entries():
    env = hexapod_gait_v0.parallel_env(n_pairs=5, zones=4, coupling="full")
    one_table = zero_controller(env, dict.fromkeys(env.possible_agents, "all"))
    assert one_table.tables["all"].size == MAX_EXPORT_ENTRIES == 4**10
    # past 2**16 entries an index needs C's unsigned long (unsigned int may have 16 bits)
    text = source_text(ExportedController.of(one_table, env.model))
    assert "table_all[262144ul * zones[HEXAPOD_L1] + 65536ul * zones[HEXAPOD_R1]" in text
    with pytest.raises(ValueError, match=r"3145728 entries .* 1048576 \(MAX_EXPORT_ENTRIES"):
        ExportedController.of(zero_controller(env, "roles"), env.model)


def test_a_controller_of_another_variant_is_refused(tmp_path):
    with pytest.raises(ValueError, match="model"):
        export_c(
            tripod_controller(cruse_v0.parallel_env()), kafka_v0.parallel_env().model, tmp_path
        )
    assert not list(tmp_path.iterdir())


# -- the command ----------------------------------------------------------------------------------
@pytest.fixture
def saved(tmp_path, monkeypatch) -> Path:
    """A Cruse tripod controller saved in the (current) directory ``tmp_path``."""
    monkeypatch.chdir(tmp_path)
    tripod_controller(cruse_v0.parallel_env()).save("controller.json")
    return tmp_path


def test_export_writes_c_or_json_beside_the_controller_or_to_out(saved, capsys):
    env = cruse_v0.parallel_env()
    expected = ExportedController.of(tripod_controller(env), env.model).step(
        env.model.decode_state(np.arange(env.model.n_states))
    )
    assert main(["export", "controller.json", "--env", "Cruse"]) == 0
    assert sorted(p.name for p in saved.glob("hexapod_controller.*")) == sorted(FILES)
    assert "controller.json on Cruse" in (saved / HEADER).read_text()
    assert (
        main(["export", "controller.json", "--env", "Cruse", "--format", "json", "--out", "a/b"])
        == 0
    )
    assert f"wrote {Path('a/b') / JSON_FILE}" in capsys.readouterr().out
    loaded = ExportedController.load(saved / "a" / "b" / JSON_FILE)
    np.testing.assert_array_equal(loaded.step(env.model.decode_state(np.arange(4096))), expected)


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["missing.json", "--env", "Cruse"], "CONTROLLER missing.json: no such file"),
        (["list.json", "--env", "Cruse"], "CONTROLLER list.json: not a controller file"),
        (["text.json", "--env", "Cruse"], "CONTROLLER text.json: not a controller file"),
        (["controller.json"], "give the controller's env with --env"),
        (["controller.json", "--env", "Kafka"], "made for the variant n_pairs=3, zones='ABDC'"),
        (["controller.json", "--env", "Cruse", "--out", "file"], "--out file: exists and is not"),
        (["missing.json", "--out", "file/sub"], "--out file/sub: file is not a directory"),
        (["controller.json", "--env", "Cruse", "--out", "dir"], f"dir/{HEADER} is a directory"),
    ],
)
def test_bad_input_is_a_clear_error_and_exit_status_2(saved, capsys, argv, message):
    (saved / "list.json").write_text("[1, 2]")
    (saved / "text.json").write_text("a controller")
    (saved / "file").write_text("")
    (saved / "dir" / HEADER).mkdir(parents=True)
    assert main(["export", *argv]) == 2
    err = capsys.readouterr().err
    assert "hexapod export: error:" in err and message in err
    assert not list(saved.rglob(f"*{SOURCE}")), "nothing is written"


def test_an_unknown_format_is_refused_by_argparse(saved, capsys):
    with pytest.raises(SystemExit) as done:
        main(["export", "controller.json", "--env", "Cruse", "--format", "rust"])
    assert done.value.code == 2
    assert "--format: invalid choice: 'rust'" in capsys.readouterr().err
