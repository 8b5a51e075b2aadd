"""What the tests of the ``hexapod`` command share: tiny budgets, running the command in a real
process, reading the rows a sweep wrote."""

from __future__ import annotations

import signal
import subprocess
import sys
import time
from pathlib import Path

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
    a terminal signals its foreground job), with SIGINT's default action: a shell that runs the
    tests in the background (``.ci/run &``) makes its children ignore SIGINT, and Python then
    never turns it into KeyboardInterrupt."""
    return subprocess.Popen(
        [sys.executable, "-m", "benchmarks.cli", *args],
        cwd=cwd,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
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
