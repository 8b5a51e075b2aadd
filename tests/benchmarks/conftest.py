"""The fixtures the tests of the ``hexapod`` command share: a swept grid, a trained controller,
a Ray instance of the run's own (each made once per test module that asks for it)."""

from __future__ import annotations

import shutil
import subprocess
import tempfile
from pathlib import Path

import pytest
from cli_helpers import GRID, TINY_EVAL, hexapod

from benchmarks.cli import main


@pytest.fixture(scope="module")
def swept(tmp_path_factory) -> tuple[Path, subprocess.CompletedProcess]:
    """A directory where GRID was swept into r.jsonl, and that sweep's process."""
    where = tmp_path_factory.mktemp("swept")
    result = hexapod("sweep", *GRID, "--results", "r.jsonl", "--workers", "2", cwd=where)
    assert result.returncode == 0, result.stderr
    return where, result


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


@pytest.fixture(scope="module")
def trained(tmp_path_factory) -> Path:
    """The folder where ``hexapod train`` saved a GA's controller.json and run.json."""
    out = tmp_path_factory.mktemp("runs") / "ga"
    args = ["train", "--algo", "ga", "--env", "Kafka", "--generations", "1", *TINY_EVAL]
    assert main([*args, "--out", str(out)]) == 0
    return out
