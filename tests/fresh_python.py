"""Code run in a fresh interpreter, for what a process settles once: ``MUJOCO_GL`` is read when
``mujoco`` is first imported, and ``import hexapod_envs`` imports what it imports only once."""

import os
import subprocess
import sys
import textwrap
from pathlib import Path


def run_python(code: str, **env: str) -> subprocess.CompletedProcess:
    """Run ``code`` (dedented) with this checkout on the path, without a display or a
    ``MUJOCO_GL`` unless ``env`` sets them."""
    root = Path(__file__).resolve().parents[1]
    environ = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "MUJOCO_GL")}
    environ["PYTHONPATH"] = str(root)
    return subprocess.run(
        [sys.executable, "-c", textwrap.dedent(code)],
        env={**environ, **env},
        capture_output=True,
        text=True,
        timeout=120,
    )
