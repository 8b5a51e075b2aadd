"""The ``hexapod`` command end to end: real processes on tiny budgets, the files they write, resume
after an interrupted or killed sweep, the Ray executor, and every kind of bad input."""

from __future__ import annotations

import csv
import json
import math
import os
import shutil
import signal
import subprocess
import sys
import tempfile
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
    """A third-party learner (``test_cli:Exploding``) whose learning fails when it is told to
    explode (as a physics variant diverges)."""

    def __init__(self, env, *, explode: bool = True, **kwargs):
        self.explode = explode
        super().__init__(env, **kwargs)

    def learn(self, env, episodes=None, steps=None, callbacks=None, progress_bar=False, **kw):
        if self.explode:
            raise ArithmeticError("boom")
        return super().learn(env, episodes, steps, callbacks, progress_bar, **kw)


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
        if name in ("train", "sweep"):  # every learner and the budget it takes
            assert "cooperative_q   --episodes or --steps" in text
            assert "ga              --generations" in text and "share roles" in text
            assert ("exactly one is required" in text) == (name == "train")
        if name == "sweep":
            assert "runs its code" in text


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
    assert result.stdout.endswith(
        "8 runs of this sweep in r.jsonl (8 new); next: hexapod report r.jsonl\n"
    )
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


def test_report_counts_a_run_once_and_says_how_many_rows_repeated_one(swept, tmp_path, capsys):
    where, _ = swept
    lines = (where / "r.jsonl").read_bytes()
    (tmp_path / "twice.jsonl").write_bytes(lines + lines)  # two files concatenated
    assert main(["report", str(tmp_path / "twice.jsonl"), "--metrics", "speed"]) == 0
    out, err = capsys.readouterr()
    assert "left out 8 row(s) that repeat a run already read (same key)" in err
    assert "8 runs in 4 groups" in out
    assert {row["n"] for row in csv.DictReader((tmp_path / "twice" / "summary.csv").open())} == {
        "2"
    }


def test_report_reads_the_run_files_train_writes_one_many_or_a_folder(trained, swept, capsys):
    run_file = trained / "run.json"
    assert main(["report", str(run_file)]) == 0
    assert "1 runs in 1 groups" in capsys.readouterr().out
    assert (trained / "run" / "summary.md").exists()
    assert main(["report", str(trained.parent)]) == 0  # a folder: every run.json under it
    assert "1 runs in 1 groups" in capsys.readouterr().out
    assert (trained.parent / "report" / "summary.csv").exists()
    both = [str(run_file), str(swept[0] / "r.jsonl")]
    assert main(["report", *both]) == 2 and "--out: give it" in capsys.readouterr().err
    assert main(["report", *both, "--out", str(trained.parent / "both")]) == 0
    assert "9 runs in 5 groups" in capsys.readouterr().out


def damaged(rows: list[bytes], line: int, text: bytes) -> bytes:
    """The lines ``rows`` with line ``line`` (1-based) replaced by ``text``."""
    return b"".join([*rows[: line - 1], text + b"\n", *rows[line:]])


def bad_row(row: dict, case: str) -> bytes:
    if case == "blank":
        return b""
    if case == "garbled":
        return b'{"format": "hexapod-gaits/sweep-result", "version": 1, "key": '
    if case == "no spec":
        row = {k: v for k, v in row.items() if k != "spec"}
    if case == "no curve":
        row = {k: v for k, v in row.items() if k != "curve"}
    if case == "seed zero":
        row = {**row, "spec": {**row["spec"], "seed": "zero"}}
    return json.dumps(row).encode()


@pytest.mark.parametrize(
    ("case", "reason"),
    [
        ("no spec", "spec: expected a table"),
        ("no curve", "curve: expected a table"),
        ("seed zero", "spec.seed: expected an integer >= 0, got 'zero'"),
        ("blank", "a blank line"),
        ("garbled", "not JSON"),
    ],
)
def test_a_bad_row_is_named_by_line_in_report_and_resume(
    swept, tmp_path, monkeypatch, capsys, case, reason
):
    where, _ = swept
    lines = (where / "r.jsonl").read_bytes().splitlines(keepends=True)
    (tmp_path / "bad.jsonl").write_bytes(damaged(lines, 3, bad_row(json.loads(lines[2]), case)))
    monkeypatch.chdir(tmp_path)
    for argv in (["report", "bad.jsonl"], ["sweep", *GRID, "--results", "bad.jsonl", "--dry-run"]):
        assert main(argv) == 2
        err = capsys.readouterr().err
        assert f"bad.jsonl:3: not a results row ({reason}" in err and "--skip-bad-rows" in err


def test_skip_bad_rows_goes_on_says_how_many_and_counts_no_bad_row_as_done(
    swept, tmp_path, monkeypatch, capsys
):
    where, _ = swept
    lines = (where / "r.jsonl").read_bytes().splitlines(keepends=True)
    row = json.loads(lines[2])
    (tmp_path / "bad.jsonl").write_bytes(damaged(lines, 3, bad_row(row, "seed zero")))
    monkeypatch.chdir(tmp_path)
    argv = ["sweep", *GRID, "--results", "bad.jsonl", "--dry-run", "--skip-bad-rows"]
    assert main(argv) == 0
    out, err = capsys.readouterr()
    assert "skipped 1 bad row(s), not counted as done" in err and "bad.jsonl:3 (spec.seed" in err
    assert "8 runs, 7 already in bad.jsonl, 1 to run" in err and f"todo  {row['key']}" in out
    assert (
        "note: cooperative_q keeps one table per leg" in err and "cooperative_q.share roles" in err
    )
    assert main(["report", "bad.jsonl", "--skip-bad-rows", "--metrics", "speed"]) == 0
    out, err = capsys.readouterr()
    assert "skipped 1 bad row(s): bad.jsonl:3 (spec.seed" in err and "7 runs in 4 groups" in out


def test_a_failing_run_is_recorded_the_others_finish_and_a_rerun_skips_or_retries_it(
    tmp_path, monkeypatch, capsys
):
    here = str(Path(__file__).parent)
    grid = ["--algo", "test_cli:Exploding", "--learner-option", "explode", "true", "false",
            "--episodes", "5", "--n-seeds", "2", *TINY_EVAL, "--workers", "1",
            "--no-batch"]  # fmt: skip
    env = {**os.environ, "PYTHONPATH": here}
    result = hexapod("sweep", *grid, cwd=tmp_path, env=env)
    assert result.returncode == 1 and "Traceback" not in result.stderr
    assert "hexapod sweep: failed: 2 run(s) of this sweep are recorded as failed" in result.stderr
    assert "test_cli:Exploding[" in result.stderr and "ArithmeticError: boom" in result.stderr
    rows = read_rows(tmp_path / "results.jsonl")
    failed = [row for row in rows if "failed" in row]
    assert len(rows) == 4 and len(failed) == 2
    assert all(row["spec"]["learner_options"]["explode"] for row in failed)
    assert all(row["failed"].startswith("ArithmeticError: boom") for row in failed)
    assert all("raise ArithmeticError" in row["traceback"] for row in failed)

    again = hexapod("sweep", *grid, cwd=tmp_path, env=env)
    assert again.returncode == 1
    assert "4 runs, 2 already in results.jsonl, 2 failed before (skipped" in again.stderr
    assert "0 to run" in again.stderr and len(read_rows(tmp_path / "results.jsonl")) == 4
    retried = hexapod("sweep", *grid, "--retry-failed", "--dry-run", cwd=tmp_path, env=env)
    assert "2 failed before (--retry-failed: they run again), 2 to run" in retried.stderr
    assert [line.split()[0] for line in retried.stdout.splitlines()].count("failed") == 2

    monkeypatch.chdir(tmp_path)
    assert main(["report", "results.jsonl", "--metrics", "speed"]) == 0
    out, err = capsys.readouterr()
    assert "2 run(s) failed" in err and "2 runs in 1 groups" in out
    summary = (tmp_path / "results" / "summary.md").read_text()
    assert "## Failed runs" in summary and summary.count("ArithmeticError: boom") == 2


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
    """A Ray instance of this test run's own: ``address="local"`` starts one even where another
    process runs a cluster on the machine (which ``ray.init()`` would join), in a temporary
    directory of its own (short: Ray's socket paths must fit in 107 bytes)."""
    ray = pytest.importorskip("ray")
    temp_dir = tempfile.mkdtemp(prefix="ray-")
    try:
        ray.init(
            address="local",
            num_cpus=2,
            include_dashboard=False,
            log_to_driver=False,
            _temp_dir=temp_dir,
        )
        yield ray.get_runtime_context().gcs_address
    finally:
        ray.shutdown()
        shutil.rmtree(temp_dir, ignore_errors=True)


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
@pytest.fixture(scope="module")
def trained(tmp_path_factory) -> Path:
    """The folder where ``hexapod train`` saved a GA's controller.json and run.json."""
    out = tmp_path_factory.mktemp("runs") / "ga"
    args = ["train", "--algo", "ga", "--env", "Kafka", "--generations", "1", *TINY_EVAL]
    assert main([*args, "--out", str(out)]) == 0
    return out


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


# -- bad input ------------------------------------------------------------------------------------
BAD_TOML = {
    "bad.toml": "algos = [ga\n",
    "unknown.toml": 'colour = "red"\n',
    "type.toml": 'n_seeds = "two"\nepisodes = 5\n',
    "typo.toml": "episodes = 5\n[learner_options.cooperative_q]\ngama = 0.9\n",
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
        (
            ["sweep", "--episodes", "5", "--executor", "ray", "--address", "127.0.0.1:1"],
            "address: no Ray cluster answers at '127.0.0.1:1'",
        ),
        (["sweep", "--episodes", "5", "--learner-option", "gamma", "2"], "gamma"),
        (["sweep", "--episodes", "5", "--learner-option", "cooperative_q.nope", "1"], "nope"),
        (["sweep", "--episodes", "5", "--learner-option", "ga.elitism", "1"], "not in algos"),
        (["sweep", "--config", "missing.toml"], "missing.toml: no such file"),
        (["sweep", "--config", "bad.toml"], "bad.toml: not valid TOML"),
        (["sweep", "--config", "unknown.toml"], "unknown key(s) ['colour']"),
        (["sweep", "--config", "type.toml"], "n_seeds: expected an integer >= 1, got 'two'"),
        (
            ["sweep", "--config", "typo.toml"],
            "learner 'cooperative_q': no option 'gama' (did you mean 'gamma'?); its options are "
            "['exploration', 'gamma', 'initial_value', 'share']",
        ),
        (["sweep", "--episodes", "5", "--learner-option", "seed", "1"], "the run's seed"),
        (
            [
                "sweep",
                "--episodes",
                "5",
                "--zipped",
                "n_pairs",
                "2",
                "3",
                "--zipped",
                "init",
                "BCBC",
            ],
            "zipped[0]: the value lists differ in length",
        ),
        (["report", "missing.jsonl"], "missing.jsonl: no such file"),
        (["report", "bad.toml"], "bad.toml:1: not a results row (not JSON: "),
        (["train", "--algo", "nope", "--env", "Kafka", "--episodes", "5"], "learner 'nope'"),
        (["train", "--algo", "cooperative_q", "--env", "Kafka"], "budget: give exactly one"),
        (
            ["train", "--algo", "cooperative_q", "--env", "Kafka", "--generations", "5"],
            "not ['generations']",
        ),
        (
            [
                "train",
                "--algo",
                "cooperative_q",
                "--env",
                "Kafka",
                "-o",
                "zones",
                "5",
                "--episodes",
                "5",
            ],
            "zones",
        ),
        (["optimal", "--env", "Nope"], "not a preset"),
        (["optimal", "--env", "Kafka", "-o", "p_fail", "-0.5"], "p_fail"),
        (["optimal", "--env", "Kafka", "--init", "XYZXYZ"], "--init"),
        (
            ["optimal", "--env", "HexapodGait", "-o", "n_pairs", "5", "-o", "zones", "4"],
            "no exact optimum: this variant has 1048576 joint states x 1024 joint actions",
        ),
        (["show", "missing.json"], "missing.json: no such file"),
        (["show", "bad.toml", "--env", "Kafka"], "not a controller file"),
        (["show", "bad.toml"], "not a controller file (not JSON"),  # before its missing run.json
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
        ["train", "ga", "--env", "Kafka"],  # the learner is --algo
        ["optimal", "--env", "Kafka", "--steps", "8"],  # the diagram's width is --gait-steps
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


# -- a new user's first day, and the harness's promises -------------------------------------------
def test_the_physics_presets_are_in_the_help_and_in_the_error(capsys):
    with pytest.raises(SystemExit):
        main(["sweep", "--help"])
    assert "KafkaPhysics, CrusePhysics, HexapodGaitPhysics" in " ".join(
        capsys.readouterr().out.split()
    )
    assert main(["sweep", "--env", "Kafkaphysics", "--episodes", "5"]) == 2
    err = capsys.readouterr().err
    assert "body (KafkaPhysics, CrusePhysics, HexapodGaitPhysics, " in err and err.count("\n") == 1


def test_the_sweep_file_holds_the_results_file_too(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "s.toml").write_text('results = "mine.jsonl"\nepisodes = 5\n')
    assert main(["sweep", "--config", "s.toml", "--dry-run"]) == 0
    assert "1 runs, 0 already in mine.jsonl, 1 to run" in capsys.readouterr().err
    assert main(["sweep", "--config", "s.toml", "--results", "flag.jsonl", "--dry-run"]) == 0
    assert "already in flag.jsonl" in capsys.readouterr().err  # the flag wins
    (tmp_path / "s.toml").write_text("results = 3\nepisodes = 5\n")
    assert main(["sweep", "--config", "s.toml"]) == 2
    assert "s.toml: results: expected a file name, got 3" in capsys.readouterr().err


def test_an_edited_row_is_refused_alike_by_the_dry_run_and_the_run(swept, tmp_path, monkeypatch,
                                                                   capsys):  # fmt: skip
    where, _ = swept
    lines = (where / "r.jsonl").read_bytes().splitlines(keepends=True)
    row = json.loads(lines[0])
    row["spec"]["seed"] = 2  # the key still says its seed
    (tmp_path / "r.jsonl").write_bytes(damaged(lines, 1, json.dumps(row).encode()))
    monkeypatch.chdir(tmp_path)
    for flags in (["--dry-run"], []):
        assert main(["sweep", *GRID, "--results", "r.jsonl", *flags]) == 2
        err = capsys.readouterr().err
        assert "r.jsonl:1: not a results row (key: " in err and "is not the hash" in err
    assert main(["report", "r.jsonl"]) == 2 and "r.jsonl:1" in capsys.readouterr().err


def test_a_full_disk_is_a_clear_error_in_the_sweep(tmp_path, monkeypatch, capsys):
    import errno

    from benchmarks.sweep import results

    real = os.write

    def full(fd, data):  # the disk holding the results file is full
        if os.readlink(f"/proc/self/fd/{fd}").endswith("results.jsonl"):
            raise OSError(errno.ENOSPC, "No space left on device")
        return real(fd, data)

    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(results.os, "write", full)
    assert main(["sweep", "--episodes", "5", *TINY_EVAL, "--workers", "1"]) == 2
    last = capsys.readouterr().err.splitlines()[-1]
    assert last == (
        "hexapod sweep: error: [Errno 28] results.jsonl: cannot write a results row: No space "
        "left on device"
    )
    assert (tmp_path / "results.jsonl").read_bytes() == b""
    assert [p.name for p in tmp_path.iterdir()] == ["results.jsonl"]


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
