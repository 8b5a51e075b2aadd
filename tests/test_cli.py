"""The ``hexapod`` command end to end: real processes on tiny budgets, the files they write, resume
after an interrupted or killed sweep, the Ray executor, and every kind of bad input."""

from __future__ import annotations

import csv
import json
import math
import os
import signal
import subprocess
import sys
import time
from importlib.metadata import entry_points
from pathlib import Path

import pytest

from agents.q_learning import CooperativeQ
from benchmarks.cli import build_parser, main
from benchmarks.commands import COMMANDS
from benchmarks.sweep import runner
from benchmarks.sweep.grid import RunSpec
from benchmarks.sweep.results import read_rows

TINY_EVAL = ["--eval-steps", "40", "--eval-rollouts", "2", "--curve-points", "10"]
GRID = [
    "--algo", "cooperative_q", "ga", "--env", "Kafka", "--vary", "p_fail", "0.0", "0.1",
    "--n-seeds", "2", "--episodes", "20", "--generations", "2", *TINY_EVAL,
]  # fmt: skip
PNG = b"\x89PNG\r\n\x1a\n"


def hexapod(*args: str, cwd: Path, **kwargs) -> subprocess.CompletedProcess:
    """Run ``hexapod ARGS`` in a new process, to its end."""
    return subprocess.run(
        [sys.executable, "-m", "benchmarks.cli", *args],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=300,
        **kwargs,
    )


def start(*args: str, cwd: Path) -> subprocess.Popen:
    """Start ``hexapod ARGS`` in a new session (its own process group, which can be signalled as
    a terminal signals its foreground job)."""
    return subprocess.Popen(
        [sys.executable, "-m", "benchmarks.cli", *args],
        cwd=cwd,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )


def rows_by_key(path: Path) -> dict[str, dict]:
    rows = read_rows(path)
    keys = [r["key"] for r in rows]
    assert len(keys) == len(set(keys)), "a run was recorded twice"
    return {r["key"]: r for r in rows}


def without_timing(rows: dict[str, dict]) -> dict[str, dict]:
    return {k: {f: v for f, v in r.items() if f != "timing"} for k, r in rows.items()}


def wait_for_rows(path: Path, count: int, process: subprocess.Popen, timeout: float = 120) -> int:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if path.exists() and path.read_bytes().count(b"\n") >= count:
            return path.read_bytes().count(b"\n")
        assert process.poll() is None, process.communicate()
        time.sleep(0.02)
    raise AssertionError(f"no {count} rows in {path} after {timeout} s")


def live_members(group: int) -> list[int]:
    """The processes of a process group that are not zombies."""
    members = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[2]) == group and fields[0] != "Z":
            members.append(int(stat.parent.name))
    return members


class Exploding(CooperativeQ):
    """A third-party learner (``test_cli:Exploding``) whose learning fails."""

    def learn(self, env, episodes=None, steps=None, callbacks=None, progress_bar=False):
        raise ArithmeticError("boom")


# -- help and the command registry ----------------------------------------------------------------
def test_the_console_script_is_the_cli():
    (script,) = entry_points(group="console_scripts", name="hexapod")
    assert script.value == "benchmarks.cli:main"


def test_help_lists_every_command_and_explains_every_option(tmp_path, capsys):
    result = hexapod("--help", cwd=tmp_path)
    assert result.returncode == 0
    for name in COMMANDS:
        assert name in result.stdout
    commands = build_parser()._subparsers._group_actions[0].choices
    assert set(commands) == set(COMMANDS)
    for name, parser in commands.items():
        with pytest.raises(SystemExit) as done:
            main([name, "--help"])
        assert done.value.code == 0
        text = capsys.readouterr().out
        for action in parser._actions:
            assert not action.option_strings or action.help, (name, action.dest)
            for flag in action.option_strings:
                assert flag in text, (name, flag)


# -- sweep and report ----------------------------------------------------------------------------
@pytest.fixture(scope="module")
def swept(tmp_path_factory) -> tuple[Path, subprocess.CompletedProcess]:
    """A directory where GRID was swept into r.jsonl, and that sweep's process."""
    where = tmp_path_factory.mktemp("swept")
    result = hexapod("sweep", *GRID, "--results", "r.jsonl", "--workers", "2", cwd=where)
    assert result.returncode == 0, result.stderr
    return where, result


def test_sweep_writes_a_row_per_run_with_its_spec_and_metrics(swept):
    where, result = swept
    assert "8 runs, 0 already in r.jsonl, 8 to run" in result.stderr
    assert "8/8" in result.stderr  # the progress bar
    rows = rows_by_key(where / "r.jsonl")
    assert len(rows) == 8
    grid = set()
    for key, row in rows.items():
        spec = RunSpec.from_dict(row["spec"])
        assert spec.key == key and spec.env == "hexapod_envs/Kafka-v0"
        budget = {"episodes": 20} if spec.algo == "cooperative_q" else {"generations": 2}
        assert spec.budget == budget
        assert set(row["metrics"]) >= {"speed", "speed_ratio", "greedy_return", "fall_rate"}
        p_fail = spec.env_options["p_fail"]
        optimum = 6.0 if p_fail == 0 else 4.542
        assert row["metrics"]["optimal_gain"] == pytest.approx(optimum, abs=1e-3)
        assert 0 < len(row["curve"]["x"]) <= 10
        grid.add((spec.algo, p_fail, spec.seed))
    assert grid == {(a, p, s) for a in ("cooperative_q", "ga") for p in (0.0, 0.1) for s in (0, 1)}


def test_rerunning_a_complete_sweep_runs_nothing(swept, monkeypatch, capsys):
    where, _ = swept
    rows = rows_by_key(where / "r.jsonl")
    again = hexapod("sweep", *GRID, "--results", "r.jsonl", cwd=where)
    assert again.returncode == 0 and "8 already in r.jsonl, 0 to run" in again.stderr
    assert rows_by_key(where / "r.jsonl") == rows
    monkeypatch.chdir(where)
    assert main(["sweep", *GRID, "--seed", "1", "--results", "r.jsonl", "--dry-run"]) == 0
    status = [line.split()[0] for line in capsys.readouterr().out.splitlines()]
    assert status.count("done") == 4 and status.count("todo") == 4  # seeds 1 and 2


def test_report_writes_tables_and_plots(swept, monkeypatch):
    where, _ = swept
    report = hexapod("report", "r.jsonl", "--out", "rep", cwd=where)
    assert report.returncode == 0, report.stderr
    out = where / "rep"
    summary = list(csv.DictReader((out / "summary.csv").open()))
    assert len(summary) == 4 and {row["n"] for row in summary} == {"2"}
    ga = [row for row in summary if row["algo"] == "ga" and row["variant"] == "p_fail=0.0"]
    mean, low, high = (float(ga[0][f"speed_{part}"]) for part in ("mean", "low", "high"))
    assert low <= mean <= high
    runs = list(csv.DictReader((out / "runs.csv").open()))
    assert sorted(row["key"] for row in runs) == sorted(rows_by_key(where / "r.jsonl"))
    markdown = (out / "summary.md").read_text()
    assert markdown in report.stdout and markdown.count("\n| ") == 5  # header + 4 groups
    for picture in ("curves.png", "speeds.png"):
        assert (out / picture).read_bytes().startswith(PNG)
    monkeypatch.chdir(where)
    assert main(["report", "r.jsonl", "--metrics", "speed"]) == 0  # default --out: r/
    assert "| speed |" in (where / "r" / "summary.md").read_text()


def test_a_failing_run_stops_the_sweep_with_status_1_and_its_traceback(tmp_path):
    here = str(Path(__file__).parent)
    result = hexapod(
        "sweep", "--algo", "test_cli:Exploding", "--episodes", "5", *TINY_EVAL, "--workers", "1",
        cwd=tmp_path, env={**os.environ, "PYTHONPATH": here},
    )  # fmt: skip
    assert result.returncode == 1
    assert (
        "hexapod sweep: failed: run hexapod_envs/Kafka-v0[]__test_cli:Exploding__0" in result.stderr
    )
    assert "ArithmeticError: boom" in result.stderr
    assert read_rows(tmp_path / "results.jsonl") == []


def test_an_interrupted_then_killed_sweep_resumes_with_no_run_lost_or_duplicated(tmp_path):
    grid = [*GRID, "--algo", "cooperative_q", "independent_q", "--n-seeds", "3"]
    grid += ["--eval-steps", "400", "--results", "r.jsonl", "--workers", "2"]
    results = tmp_path / "r.jsonl"
    total = 2 * 2 * 3

    first = start("sweep", *grid, cwd=tmp_path)  # Ctrl-C in a terminal: SIGINT to the group
    wait_for_rows(results, 1, first)
    os.killpg(first.pid, signal.SIGINT)
    _, stderr = first.communicate(timeout=60)
    assert first.returncode == 130, stderr
    assert "run the same command again" in stderr and "Traceback" not in stderr
    after_first = len(rows_by_key(results))
    assert 1 <= after_first < total

    second = start("sweep", *grid, cwd=tmp_path)  # a killed process: SIGKILL to the sweep alone
    wait_for_rows(results, after_first + 1, second)
    second.kill()
    second.wait()
    deadline = time.monotonic() + 20
    while live_members(second.pid) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not live_members(second.pid), "workers outlived the killed sweep"
    after_second = len(rows_by_key(results))
    assert after_first < after_second < total

    last = hexapod("sweep", *grid, cwd=tmp_path)
    assert last.returncode == 0, last.stderr
    assert f"{after_second} already in r.jsonl, {total - after_second} to run" in last.stderr
    rows = rows_by_key(results)
    assert len(rows) == total
    for row in list(rows.values())[:2]:  # the rows are those of uninterrupted runs
        fresh = runner.run(row["spec"])
        assert fresh["metrics"] == row["metrics"] and fresh["curve"] == row["curve"]


@pytest.fixture(scope="module")
def ray_address():
    ray = pytest.importorskip("ray")
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    yield ray.get_runtime_context().gcs_address
    ray.shutdown()


def test_local_and_ray_executors_write_identical_results(swept, ray_address):
    where, _ = swept
    remote = hexapod(
        "sweep", *GRID, "--results", "ray.jsonl", "--executor", "ray", "--address", ray_address,
        cwd=where,
    )  # fmt: skip
    assert remote.returncode == 0, remote.stderr
    local_rows = without_timing(rows_by_key(where / "r.jsonl"))
    assert len(local_rows) == 8
    assert without_timing(rows_by_key(where / "ray.jsonl")) == local_rows


def test_a_failing_ray_task_raises_run_failed(ray_address):
    from benchmarks.sweep.executors import RayExecutor, RunFailed

    with pytest.raises(RunFailed, match="math domain error"):
        list(RayExecutor().map_unordered(math.sqrt, [4.0, -1.0]))


# -- train, show, optimal ------------------------------------------------------------------------
def test_train_saves_a_reproducible_controller_curve_and_gait_that_show_displays(
    tmp_path, monkeypatch, capsys
):
    args = ["train", "ga", "--env", "Kafka", "--generations", "3", *TINY_EVAL]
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

    learner = hexapod(
        "train", "cooperative_q", "--env", "Cruse", "--episodes", "5", "-o", "max_cycles", "20",
        *TINY_EVAL, "--out", "q", cwd=tmp_path,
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
        (["--env", "Cruse"], ["4.0000 clicks/step", "averaged over the initial states"]),
        (["--env", "Kafka", "-o", "fall_penalty", "0"], ["8.0000 clicks/step", "period 3"]),
    ):
        assert main(["optimal", *argv]) == 0
        out = capsys.readouterr().out
        for text in expected:
            assert text in out


# -- bad input ------------------------------------------------------------------------------------
BAD_TOML = {
    "bad.toml": "algos = [ga\n",
    "unknown.toml": 'colour = "red"\n',
    "type.toml": 'n_seeds = "two"\nepisodes = 5\n',
}


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["sweep", "--algo", "nope", "--episodes", "5"], "learner 'nope': not in the registry"),
        (["sweep", "--vary", "p_fail", "2", "--episodes", "5"], "p_fail"),
        (["sweep", "--vary", "colour", "red", "--episodes", "5"], "unknown option"),
        (["sweep", "--vary", "p_fail", "--episodes", "5"], "--vary p_fail: give at least one"),
        (["sweep", "--vary", "zones", "3", "--vary", "zones", "4", "--episodes", "5"], "twice"),
        (["sweep", "--env", "Nope", "--episodes", "5"], "not a preset"),
        (["sweep"], "budget"),
        (["sweep", "--steps", "5", "--episodes", "5"], "budget: learner 'cooperative_q'"),
        (["sweep", "--episodes", "5", "--address", "auto"], "address: only the 'ray'"),
        (["sweep", "--episodes", "5", "--learner-option", "cooperative_q", "gamma", "2"], "gamma"),
        (["sweep", "--episodes", "5", "--learner-option", "cooperative_q", "nope", "1"], "nope"),
        (["sweep", "--episodes", "5", "--learner-option", "ga", "elitism", "1"], "not in algos"),
        (["sweep", "--config", "missing.toml"], "missing.toml: no such file"),
        (["sweep", "--config", "bad.toml"], "bad.toml: not valid TOML"),
        (["sweep", "--config", "unknown.toml"], "unknown key(s) ['colour']"),
        (["sweep", "--config", "type.toml"], "n_seeds: expected an integer >= 1, got 'two'"),
        (["report", "missing.jsonl"], "missing.jsonl: no such file"),
        (["report", "bad.toml"], "bad.toml:1: not a results row"),
        (["train", "nope", "--env", "Kafka", "--episodes", "5"], "learner 'nope'"),
        (["train", "cooperative_q", "--env", "Kafka"], "budget: give exactly one"),
        (["train", "cooperative_q", "--env", "Kafka", "--generations", "5"], "not ['generations']"),
        (
            ["train", "cooperative_q", "--env", "Kafka", "-o", "zones", "5", "--episodes", "5"],
            "zones",
        ),
        (["optimal", "--env", "Nope"], "not a preset"),
        (["optimal", "--env", "Kafka", "-o", "p_fail", "-0.5"], "p_fail"),
        (["optimal", "--env", "Kafka", "--init", "XYZXYZ"], "--init"),
        (["show", "missing.json"], "missing.json: no such file"),
        (["show", "bad.toml", "--env", "Kafka"], "not a controller file"),
        (["show", "bad.toml"], "give the controller's env with --env"),
    ],
)
def test_bad_input_is_a_clear_error_and_exit_status_2(tmp_path, monkeypatch, capsys, argv, message):
    monkeypatch.chdir(tmp_path)
    for name, text in BAD_TOML.items():
        (tmp_path / name).write_text(text)
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert f"hexapod {argv[0]}: error:" in err and message in err
    assert not (tmp_path / "results.jsonl").exists()


@pytest.mark.parametrize(
    "argv",
    [
        ["sweep", "--n-seeds", "0"],
        ["sweep", "--seed", "-1"],
        ["sweep", "--executor", "dask"],
        ["sweep", "--colour", "red"],
        ["train", "ga"],
        ["frobnicate"],
    ],
)
def test_bad_flags_are_rejected_by_argparse_with_status_2(argv, capsys):
    with pytest.raises(SystemExit) as done:
        main(argv)
    assert done.value.code == 2
    assert "error:" in capsys.readouterr().err


def test_a_bad_flag_in_a_real_process(tmp_path):
    (tmp_path / "bad.toml").write_text(BAD_TOML["bad.toml"])
    for args, message in (
        (["sweep", "--config", "bad.toml"], "bad.toml: not valid TOML"),
        (["sweep", "--episodes", "many"], "expected an integer >= 1, got 'many'"),
    ):
        result = hexapod(*args, cwd=tmp_path)
        assert result.returncode == 2 and message in result.stderr
        assert "Traceback" not in result.stderr
