"""``hexapod train``, ``show``, ``optimal`` and ``export`` end to end: the controllers and runs
they write and read, malformed controllers, output paths checked before the work starts."""

from __future__ import annotations

import csv
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
from cli_helpers import PNG, TINY_EVAL, hexapod

from benchmarks.cli import main
from benchmarks.sweep import runner
from benchmarks.sweep.grid import RunSpec


# -- train, show, optimal -------------------------------------------------------------------------
def test_train_notes_when_a_tabular_learner_shares_no_table_between_legs(tmp_path, capsys):
    args = ["train", "--env", "Kafka", "--episodes", "2", *TINY_EVAL, "--out", str(tmp_path)]
    assert main([*args, "--algo", "hysteretic_q"]) == 0
    err = capsys.readouterr().err
    assert "note: hysteretic_q keeps one table per leg (share not given)" in err
    assert "--learner-option share roles" in err
    for extra in (["--learner-option", "share", "roles"], ["--learner-option", "share", "null"]):
        assert main([*args, "--algo", "hysteretic_q", *extra]) == 0
        assert "note:" not in capsys.readouterr().err
    assert main([*args[:3], "--generations", "1", *args[5:], "--algo", "ga"]) == 0
    assert "note:" not in capsys.readouterr().err  # the GA shares by roles already


def _controller_cases(trained: Path) -> dict[str, tuple[str | None, str | None, str]]:
    """case -> (controller.json text, run.json text (None: none), the message)."""
    controller = json.loads((trained / "controller.json").read_text())
    run = json.loads((trained / "run.json").read_text())
    huge = {**controller, "tables": {**controller["tables"], "front": [2**70]}}
    return {
        "a list": ("[1]", None, "not a controller file (expected a JSON object, got [1])"),
        "null": ("null", None, "not a controller file (expected a JSON object, got None)"),
        "tables null": ('{"tables": null}', None, "not a controller file of format version 2"),
        "a huge entry": (json.dumps(huge), None, "tables['front']: expected actions from 0"),
        "truncated": (json.dumps(controller)[:50], None, "not a controller file (not JSON"),
        "5000 digits": (
            json.dumps(controller).replace("[", "[" + "9" * 5000 + ", ", 1),
            None,
            "not a controller file (not JSON: Exceeds the limit (4300 digits)",
        ),
        "nested": ("[" * 10**5, None, "not a controller file (not JSON: nested more than 64"),
        "env 5": (
            json.dumps(controller),
            json.dumps({**run, "spec": {**run["spec"], "env": 5}}),
            "run.json: not a run.json written by train: spec.env: expected a non-empty string",
        ),
    }


@pytest.mark.parametrize(
    "case",
    [
        "a list",
        "null",
        "tables null",
        "a huge entry",
        "truncated",
        "5000 digits",
        "nested",
        "env 5",
    ],
)
def test_show_names_the_file_and_its_problem_for_a_malformed_controller(
    trained, tmp_path, capsys, case
):
    controller, run, message = _controller_cases(trained)[case]
    (tmp_path / "controller.json").write_text(controller)
    if run is not None:
        (tmp_path / "run.json").write_text(run)
    assert main(["show", str(tmp_path / "controller.json")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("hexapod show: error: ") and message in err, err
    if run is None:  # the controller's own problem, although no run.json is beside it
        assert "CONTROLLER " in err and str(tmp_path / "controller.json") in err


def test_a_linked_controller_finds_the_run_json_beside_its_target(trained, tmp_path, capsys):
    (tmp_path / "link.json").symlink_to(trained / "controller.json")
    assert main(["show", str(tmp_path / "link.json")]) == 0
    alone = tmp_path / "alone"
    alone.mkdir()
    (alone / "controller.json").write_text((trained / "controller.json").read_text())
    (tmp_path / "lonely.json").symlink_to(alone / "controller.json")
    capsys.readouterr()
    assert main(["show", str(tmp_path / "lonely.json")]) == 2
    err = capsys.readouterr().err
    assert f"no run.json beside it ({tmp_path}/run.json nor {alone}/run.json: no such file)" in err
    assert "give the controller's env with --env" in err and len(err.splitlines()) == 1


@pytest.mark.parametrize("command", ["show", "export"])
def test_a_controller_that_is_no_regular_file_is_refused_naming_it(command, tmp_path, capsys):
    argv = [command, "/dev/zero", "--env", "Kafka"]
    assert main([*argv, "--out", str(tmp_path)] if command == "export" else argv) == 2
    err = capsys.readouterr().err
    assert "/dev/zero: not a regular file, expected a controller file" in err, err
    assert len(err.splitlines()) == 1


def test_a_data_file_never_causes_an_import(trained, tmp_path, monkeypatch, capsys):
    (tmp_path / "hexapod_test_plugin.py").write_text("open('imported', 'w').close()\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.chdir(tmp_path)
    (tmp_path / "controller.json").write_text((trained / "controller.json").read_text())
    run = json.loads((trained / "run.json").read_text())
    run["spec"]["env"] = "hexapod_test_plugin:hexapod_envs/Kafka-v0"
    run["key"] = RunSpec.from_dict(run["spec"]).key  # a row whose key is its spec's
    (tmp_path / "run.json").write_text(json.dumps(run))
    assert main(["show", "controller.json"]) == 2
    assert "give --env hexapod_test_plugin:hexapod_envs/Kafka-v0" in capsys.readouterr().err
    assert not (tmp_path / "imported").exists()
    assert main(["report", "run.json"]) == 0 and not (tmp_path / "imported").exists()
    argv = ["show", "controller.json", "--env", "hexapod_test_plugin:hexapod_envs/Kafka-v0"]
    assert main(argv) == 0 and (tmp_path / "imported").exists()  # named by the user: imported


@pytest.mark.parametrize(
    "argv",
    [
        ["train", "--algo", "..x:Y", "--env", "Kafka", "--episodes", "5"],
        ["train", "--algo", "cooperative_q", "--env", "..x:y", "--episodes", "5"],
        ["sweep", "--algo", ".x:Y", "--episodes", "5"],
        ["optimal", "--env", "..x:y"],
    ],
)
def test_a_relative_module_name_is_a_clear_error(argv, capsys):
    assert main(argv) == 2
    assert "is not a module name" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("argv", "message", "work"),
    [
        (["train", "--out", "afile"], "--out afile: exists and is not a directory", "runner.build"),
        (["train", "--out", "afile/sub"], "afile is not a directory", "runner.build"),
        (
            ["train", "--out", "adir/controller.json/.."],
            "is a directory, not a file",
            "runner.build",
        ),
        (
            ["sweep", "--results", "afile/r.jsonl"],
            "afile is not a directory",
            "sweep.check_options",
        ),
        (["sweep", "--results", "adir"], "--results adir: is a directory", "sweep.check_options"),
        (["report", "r.jsonl", "--out", "afile"], "--out afile: exists", "report.read_results"),
        (["throughput", "--out", "afile"], "--out afile: exists", "throughput.measure"),
    ],
)
def test_every_output_path_is_checked_before_the_work_starts(
    tmp_path, monkeypatch, capsys, argv, message, work
):
    from benchmarks.commands import report, sweep
    from benchmarks.throughput import report as throughput

    owners = {"runner": runner, "sweep": sweep, "report": report, "throughput": throughput}
    owner, _, name = work.partition(".")

    def started(*args, **kwargs):
        raise AssertionError(f"{work} ran before the output path was checked")

    monkeypatch.setattr(owners[owner], name, started)
    monkeypatch.chdir(tmp_path)
    (tmp_path / "afile").write_text("")
    (tmp_path / "adir" / "controller.json").mkdir(parents=True)
    budget = {"train": ["--algo", "ga", "--env", "Kafka", "--generations", "1"]}
    budget["sweep"] = ["--episodes", "1"]
    assert main([argv[0], *budget.get(argv[0], []), *argv[1:]]) == 2
    assert message in capsys.readouterr().err


@pytest.mark.parametrize(
    ("physics", "message"),
    [
        ("afile/walk.gif", "--physics afile/walk.gif: afile is not a directory"),
        ("adir", "--physics adir: is a directory, expected a file"),
        ("walk.png", "--physics walk.png: expected a file name ending in .gif"),
    ],
)
def test_show_checks_its_physics_gif_before_the_work_starts(
    trained, tmp_path, monkeypatch, capsys, physics, message
):
    from benchmarks.commands import show

    def started(*args, **kwargs):
        raise AssertionError("show's work ran before --physics was checked")

    for name in ("cycle_summary", "physics_gif"):
        monkeypatch.setattr(show, name, started)
    monkeypatch.chdir(tmp_path)
    (tmp_path / "afile").write_text("")
    (tmp_path / "adir").mkdir()
    assert main(["show", str(trained / "controller.json"), "--physics", physics]) == 2
    assert message in capsys.readouterr().err


def closed_stdout_run(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    """Run ``hexapod ARGS`` with its standard output a pipe already closed for reading (as
    ``| head -1`` leaves it once head has its line)."""
    read, write = os.pipe()
    os.close(read)
    try:
        return subprocess.run(
            [sys.executable, "-m", "benchmarks.cli", *args],
            cwd=cwd, stdout=write, stderr=subprocess.PIPE, text=True, timeout=120,
        )  # fmt: skip
    finally:
        os.close(write)


def test_a_closed_stdout_ends_every_command_quietly_and_a_huge_sweep_streams(trained, tmp_path):
    shown = closed_stdout_run("show", str(trained / "controller.json"), cwd=tmp_path)
    assert shown.returncode == 141 and shown.stderr == ""
    listed = closed_stdout_run(
        "sweep", "--n-seeds", "10000000", "--episodes", "5", "--dry-run", cwd=tmp_path
    )
    assert listed.returncode == 141, listed.stderr
    assert "10000000 runs, 0 already in results.jsonl" in listed.stderr
    assert "Traceback" not in listed.stderr and "Error" not in listed.stderr


def test_train_saves_a_reproducible_controller_curve_and_gait_that_show_displays(
    tmp_path, monkeypatch, capsys
):
    args = ["train", "--algo", "ga", "--env", "Kafka", "--generations", "3", *TINY_EVAL]
    one = hexapod(*args, "--seed", "4", "--out", "one", cwd=tmp_path)
    assert one.returncode == 0, one.stderr
    two = hexapod(*args, "--seed", "4", "--out", "two", cwd=tmp_path)
    assert two.returncode == 0, two.stderr
    for name in ("controller.json", "curve.csv", "gait.txt"):
        assert (tmp_path / "one" / name).read_text() == (tmp_path / "two" / name).read_text()
    run = json.loads((tmp_path / "one" / "run.json").read_text())
    assert run["spec"]["seed"] == 4 and run["spec"]["budget"] == {"generations": 3}
    assert run["metrics"] == json.loads((tmp_path / "two" / "run.json").read_text())["metrics"]
    assert run["key"] == RunSpec.from_dict(run["spec"]).key
    curve = list(csv.reader((tmp_path / "one" / "curve.csv").open()))
    fitness = "best fitness (fraction of all starts reaching the target gait)"
    assert curve[0] == ["generation", fitness]
    assert len(curve) == 1 + 4
    assert (tmp_path / "one" / "curve.png").read_bytes().startswith(PNG)
    gait = (tmp_path / "one" / "gait.txt").read_text().splitlines()
    assert [line.split()[0] for line in gait[:6]] == ["L1", "L2", "L3", "R1", "R2", "R3"]
    assert gait[0].split()[1].startswith("B")  # Kafka starts in BCBCBC
    assert gait[0] in one.stdout

    shown = hexapod("show", "one/controller.json", cwd=tmp_path)
    assert shown.returncode == 0, shown.stderr
    assert "limit cycle from BCBCBC" in shown.stdout and gait[0] in shown.stdout
    assert "of the joint states" in shown.stdout
    other = hexapod(
        "show", "one/controller.json", "--env", "Kafka", "--init", "CCCCCC", cwd=tmp_path
    )
    assert other.returncode == 0 and "limit cycle from CCCCCC" in other.stdout
    monkeypatch.chdir(tmp_path)  # export finds the env in run.json too, and writes beside it
    assert main(["export", "one/controller.json", "--format", "json"]) == 0
    exported = json.loads((tmp_path / "one" / "hexapod_controller.json").read_text())
    assert exported["source"] == "one/controller.json on hexapod_envs/Kafka-v0"
    assert exported["variant"]["zones"] == "ABC" and exported["variant"]["coupling"] == "full"

    learner = hexapod(
        "train", "--algo", "cooperative_q", "--env", "Cruse", "--episodes", "5",
        "-o", "max_cycles", "20", *TINY_EVAL, "--out", "q", cwd=tmp_path,
    )  # fmt: skip
    assert learner.returncode == 0, learner.stderr
    assert "5/5" in learner.stderr  # the progress bar
    assert json.loads((tmp_path / "q" / "run.json").read_text())["spec"]["env_options"] == {
        "max_cycles": 20
    }


def test_optimal_prints_the_reference_figures(tmp_path, capsys):
    result = hexapod("optimal", "--env", "Kafka", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    for text in ("6.0000 clicks/step", "(10 steps): 60.0000", "period 4, a tripod"):
        assert text in result.stdout
    for argv, expected in (
        (
            ["--env", "Cruse"],
            [
                "4.0000 clicks/step",
                "averaged over the initial states",
                "its first 2 step(s), before its cycle, are a transient",
                "(1 fall(s) here)",
                "transient-free, from its best start CDCDCD",
            ],
        ),
        (["--env", "Kafka", "-o", "fall_penalty", "0"], ["8.0000 clicks/step", "period 3"]),
    ):
        assert main(["optimal", *argv]) == 0
        out = capsys.readouterr().out
        for text in expected:
            assert text in out


def test_the_models_analysis_of_a_body_says_so_and_physics_walks_the_bodys_options(
    trained, tmp_path, monkeypatch, capsys
):
    from benchmarks.commands import show

    walked = {}

    def walk(path, model, policy, init, *, steps, seed, params=None):
        walked["params"] = params
        return "walked"

    monkeypatch.setattr(show, "physics_gif", walk)
    controller = str(trained / "controller.json")
    gif = str(tmp_path / "walk.gif")
    assert main(["show", controller, "--env", "KafkaPhysics", "-o", "friction", "0.5",
                 "--physics", gif]) == 0  # fmt: skip
    out = capsys.readouterr().out
    assert "of the kinematic model of this variant's legs" in out
    assert "the body's options friction do not enter it; --physics walks the body" in out
    assert walked["params"].friction == 0.5
    assert main(["show", controller, "--env", "Kafka", "--physics", gif]) == 0
    assert "kinematic model" not in capsys.readouterr().out and walked["params"] is None
    assert main(["optimal", "--env", "KafkaPhysics", "-o", "friction", "0.5"]) == 0
    out = capsys.readouterr().out
    assert out.splitlines()[1].startswith("the optimum below: of the kinematic model")
    assert "the body's options friction do not enter it" in out
