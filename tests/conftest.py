"""Test-session setup: MuJoCo renders headless through EGL unless ``MUJOCO_GL`` says otherwise,
set before any test module imports ``mujoco`` (which reads it once, when first imported)."""

import os

os.environ.setdefault("MUJOCO_GL", "egl")
