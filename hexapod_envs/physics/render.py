"""Pictures of the simulated robot: ``rgb_array`` frames through MuJoCo's renderer, and a GIF of
a controller walking.

MuJoCo needs an OpenGL context to render. On a machine without a display set ``MUJOCO_GL=egl``
(or ``osmesa``) in the environment before ``mujoco`` is first imported; where no context can be
made, :class:`PhysicsRenderer` raises a ``RuntimeError`` that says so.
"""

from __future__ import annotations

import os
from collections.abc import Iterable
from pathlib import Path
from typing import BinaryIO

import mujoco
import numpy as np

from hexapod_envs import validation as check
from hexapod_envs.files import gif_file, write_atomically
from hexapod_envs.model import HexapodModel
from hexapod_envs.physics.mjcf import MAX_FRAME
from hexapod_envs.physics.params import PhysicsParams
from hexapod_envs.physics.robots import PhysicsRobotBatch
from hexapod_envs.walking import Walk, walk


class PhysicsRenderer:
    """Renders one robot of a :class:`PhysicsRobotBatch` from its ``side`` camera (which follows
    the torso) as ``height x width x 3`` uint8 frames."""

    _gl_failure: str | None = None
    """Why no OpenGL context could be made, once one could not: MuJoCo's renderer aborts the
    process if asked again (``__cxa_guard_acquire detected recursive initialization``), so a
    process asks once."""

    def __init__(self, robots: PhysicsRobotBatch, width: int = 480, height: int = 360) -> None:
        check.integer("width", width, 16, MAX_FRAME[0])
        check.integer("height", height, 16, MAX_FRAME[1])
        self.robots = robots
        model = robots.simulation.mj_model
        if PhysicsRenderer._gl_failure is not None:
            raise RuntimeError(PhysicsRenderer._gl_failure)
        try:
            self._renderer = mujoco.Renderer(model, height, width)
        except Exception as error:  # FatalError, or the GL library's own error, by platform
            gl = os.environ.get("MUJOCO_GL")
            PhysicsRenderer._gl_failure = (
                f"MuJoCo could not create an OpenGL context to render (MUJOCO_GL={gl!r}): on a "
                "machine without a display, set MUJOCO_GL=egl (or osmesa) in the environment "
                f"before mujoco is imported ({type(error).__name__}: {error})"
            )
            raise RuntimeError(PhysicsRenderer._gl_failure) from error
        self._data = mujoco.MjData(model)

    def frame(self, robot: int = 0) -> np.ndarray:
        """Robot ``robot``'s current picture."""
        check.integer("robot", robot, 0, self.robots.n - 1)
        self.robots.simulation.data(robot, self._data)
        self._renderer.update_scene(self._data, camera="side")
        return self._renderer.render()

    def close(self) -> None:
        self._renderer.close()


class GifStream:
    """Writes frames (uint8 ``H x W x 3``) to an open binary ``file`` as one looping GIF at ``fps``
    frames per second, each as it comes (one frame in memory, however long the GIF), all in the
    palette of the first (so colours do not flicker between frames); :meth:`close` ends it."""

    def __init__(self, file: BinaryIO, fps: float) -> None:
        check.number("fps", fps, 0.0, 100.0, low_open=True)
        self._file = file
        self._duration = round(1000 / fps)  # ms; GIF stores hundredths of a second
        self._palette = None
        self.frames = 0

    def add(self, frame: np.ndarray) -> None:
        """Append ``frame``."""
        from PIL import GifImagePlugin, Image  # Pillow, a dependency of matplotlib's

        image = Image.fromarray(frame)
        if self._palette is None:
            self._palette = image.quantize(256)
            header, _ = GifImagePlugin.getheader(self._palette, info={"loop": 0})
            self._file.write(b"".join(header))
            indexed = self._palette
        else:
            indexed = image.quantize(palette=self._palette, dither=Image.Dither.NONE)
        self._file.write(b"".join(GifImagePlugin.getdata(indexed, duration=self._duration)))
        self.frames += 1

    def close(self) -> None:
        """End the GIF (its trailer); a ValueError if no frame was added."""
        if not self.frames:
            raise ValueError("frames: expected at least one frame, got none")
        self._file.write(b";")


def write_gif(path: str | Path, frames: Iterable[np.ndarray], fps: float) -> Path:
    """Write ``frames`` (uint8 ``H x W x 3``, any iterable: they are read one at a time) as a
    looping GIF at ``fps`` frames per second, atomically."""
    gif_file(path)

    def write(file: BinaryIO) -> None:
        gif = GifStream(file, fps)
        for frame in frames:
            gif.add(frame)
        gif.close()

    return write_atomically(path, write)


def walk_gif(
    path: str | Path,
    model: HexapodModel,
    policy: np.ndarray,
    *,
    params: PhysicsParams | None = None,
    init=None,
    steps: int = 24,
    seed: int = 0,
    frames_per_step: int = 5,
    width: int = 480,
    height: int = 360,
) -> tuple[Path, Walk]:
    """Write a GIF of one robot walking under the joint ``policy`` (``[n_states]`` joint action
    per joint state, e.g. ``solve_average_reward(model).policy``) for ``steps`` decision steps
    from ``init`` (the model's by default), every draw from ``seed``, in real time,
    ``frames_per_step`` frames a step: ``(the GIF's path, what the robot walked)`` (the
    :class:`~hexapod_envs.walking.Walk` of :func:`~hexapod_envs.physics.walking.walk_body` with the
    same arguments: rendering changes nothing)."""
    check.integer("frames_per_step", frames_per_step, 1)
    gif_file(path)
    robots = PhysicsRobotBatch(model, 1, params)
    rng = np.random.default_rng(check.seed("seed", seed))
    robots.reset(rng, init)
    renderer = PhysicsRenderer(robots, width, height)
    walked: list[Walk] = []

    def write(file: BinaryIO) -> None:
        gif = GifStream(file, fps=frames_per_step / robots.params.decision_period)

        def draw() -> None:
            gif.add(renderer.frame())

        draw()
        walked.append(walk(robots, policy, steps, rng, on_frame=draw, frames=frames_per_step))
        gif.close()

    try:
        written = write_atomically(path, write)
    finally:
        renderer.close()
    return written, walked[0]
