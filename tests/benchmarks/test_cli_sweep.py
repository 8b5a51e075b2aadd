"""``hexapod sweep`` and ``hexapod report`` end to end: real processes on tiny budgets, the rows
they write, resume after an interrupted or killed sweep, the Ray executor, bad rows."""

from __future__ import annotations

import csv
import json
import math
import os
import signal
import time
from pathlib import Path

import pytest
from cli_helpers import (
    GRID,
    PNG,
    TINY_EVAL,
    hexapod,
    live_members,
    rows_by_key,
    start,
    wait_for_rows,
    without_timing,
)

from agents.q_learning import CooperativeQ
from benchmarks.cli import main
from benchmarks.sweep import runner
from benchmarks.sweep.grid import RunSpec
from benchmarks.sweep.results import read_rows


# -- sweep and report -----------------------------------------------------------------------------
class Exploding(CooperativeQ):
    """A third-party learner (``test_cli_sweep:Exploding``) whose learning fails when it is told to
    explode (as a physics variant diverges)."""

    def __init__(self, env, *, explode: bool = True, **kwargs):
        self.explode = explode
        super().__init__(env, **kwargs)

    def learn(self, env, episodes=None, steps=None, callbacks=None, progress_bar=False, **kw):
        if self.explode:
            raise ArithmeticError("boom")
        return super().learn(env, episodes, steps, callbacks, progress_bar, **kw)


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
    grid = ["--algo", "test_cli_sweep:Exploding", "--learner-option", "explode", "true", "false",
            "--episodes", "5", "--n-seeds", "2", *TINY_EVAL, "--workers", "1",
            "--no-batch"]  # fmt: skip
    env = {**os.environ, "PYTHONPATH": here}
    result = hexapod("sweep", *grid, cwd=tmp_path, env=env)
    assert result.returncode == 1 and "Traceback" not in result.stderr
    assert "hexapod sweep: failed: 2 run(s) of this sweep are recorded as failed" in result.stderr
    assert "test_cli_sweep:Exploding[" in result.stderr and "ArithmeticError: boom" in result.stderr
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
    # 24 runs alone of half a second or so each (batched, the whole sweep takes a second): each
    # signal arrives with runs left, however loaded the machine
    algos = ["cooperative_q", "independent_q", "hysteretic_q", "distributed_q"]
    grid = [*GRID, "--algo", *algos, "--n-seeds", "3", "--episodes", "1000", "--no-batch"]
    grid += ["--eval-steps", "400", "--results", "r.jsonl", "--workers", "2"]
    results = tmp_path / "r.jsonl"
    total = len(algos) * 2 * 3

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


# -- a new user's first sweep, and the harness's promises -----------------------------------------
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
