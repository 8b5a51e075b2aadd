"""Test-session setup: MuJoCo renders headless through EGL unless ``MUJOCO_GL`` says otherwise,
set before any test module imports ``mujoco`` (which reads it once, when first imported); and the
session's one smoke reproduction, which the tests of ``hexapod reproduce`` share."""

import fcntl
import os
import subprocess
import sys
from pathlib import Path

import pytest
from smoke import SMOKE_SEED

os.environ.setdefault("MUJOCO_GL", "egl")


@pytest.fixture(scope="session")
def smoke_reproduction(tmp_path_factory) -> tuple[Path, str, str]:
    """The session's one smoke reproduction (``hexapod reproduce --smoke`` in a real process, on a
    pool of two workers, seed :data:`SMOKE_SEED`): its folder, stdout and stderr. Made once per
    session, whichever pytest-xdist worker asks first (the others wait for it, then read it)."""
    base = tmp_path_factory.getbasetemp()
    shared = base.parent if os.environ.get("PYTEST_XDIST_WORKER") else base
    where = shared / "smoke-reproduction"
    out, logs = where / "out", [where / "stdout.txt", where / "stderr.txt"]
    where.mkdir(exist_ok=True)
    with (shared / "smoke-reproduction.lock").open("w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        if not all(log.exists() for log in logs):
            command = ["reproduce", "--smoke", "--out", str(out), "--seed", str(SMOKE_SEED)]
            done = subprocess.run(
                [sys.executable, "-m", "benchmarks.cli", *command, "--workers", "2"],
                capture_output=True,
                text=True,
                timeout=300,
            )
            assert done.returncode == 0, done.stderr
            logs[1].write_text(done.stderr)
            logs[0].write_text(done.stdout)  # written last: the run is complete
    return out, logs[0].read_text(), logs[1].read_text()
