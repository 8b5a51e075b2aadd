"""Pictures of the simulated robot: ``rgb_array`` frames through MuJoCo's renderer, and a GIF of
a controller walking.

MuJoCo needs an OpenGL context to render. On a machine without a display set ``MUJOCO_GL=egl``
(or ``osmesa``) in the environment before ``mujoco`` is first imported; where no context can be
made, :class:`PhysicsRenderer` raises a ``RuntimeError`` that says so.
"""

from __future__ import annotations

import io
import os
from pathlib import Path

import mujoco
import numpy as np

from hexapod_envs import validation as check
from hexapod_envs.files import write_atomically
from hexapod_envs.model import HexapodModel
from hexapod_envs.physics.mjcf import MAX_FRAME
from hexapod_envs.physics.params import PhysicsParams
from hexapod_envs.physics.robots import PhysicsRobotBatch
from hexapod_envs.walking import Walk, walk


class PhysicsRenderer:
    """Renders one robot of a :class:`PhysicsRobotBatch` from its ``side`` camera (which follows
    the torso) as ``height x width x 3`` uint8 frames."""

    def __init__(self, robots: PhysicsRobotBatch, width: int = 480, height: int = 360) -> None:
        check.integer("width", width, 16, MAX_FRAME[0])
        check.integer("height", height, 16, MAX_FRAME[1])
        self.robots = robots
        model = robots.simulation.mj_model
        try:
            self._renderer = mujoco.Renderer(model, height, width)
        except Exception as error:  # FatalError, or the GL library's own error, by platform
            gl = os.environ.get("MUJOCO_GL")
            raise RuntimeError(
                f"MuJoCo could not create an OpenGL context to render (MUJOCO_GL={gl!r}): on a "
                "machine without a display, set MUJOCO_GL=egl (or osmesa) in the environment "
                f"before mujoco is imported ({type(error).__name__}: {error})"
            ) from error
        self._data = mujoco.MjData(model)

    def frame(self, robot: int = 0) -> np.ndarray:
        """Robot ``robot``'s current picture."""
        check.integer("robot", robot, 0, self.robots.n - 1)
        self.robots.simulation.data(robot, self._data)
        self._renderer.update_scene(self._data, camera="side")
        return self._renderer.render()

    def close(self) -> None:
        self._renderer.close()


def write_gif(path: str | Path, frames: list[np.ndarray], fps: float) -> Path:
    """Write ``frames`` (uint8 ``H x W x 3``) as a looping GIF at ``fps`` frames per second,
    atomically."""
    from PIL import Image  # Pillow, a dependency of matplotlib's

    check.number("fps", fps, 0.0, 100.0, low_open=True)
    if not frames:
        raise ValueError("frames: expected at least one frame, got none")
    images = [Image.fromarray(frame) for frame in frames]
    buffer = io.BytesIO()
    images[0].save(
        buffer,
        format="GIF",
        save_all=True,
        append_images=images[1:],
        duration=round(1000 / fps),
        loop=0,
    )
    return write_atomically(path, lambda file: file.write(buffer.getvalue()))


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
    robots = PhysicsRobotBatch(model, 1, params)
    rng = np.random.default_rng(check.seed("seed", seed))
    robots.reset(rng, init)
    renderer = PhysicsRenderer(robots, width, height)
    try:
        frames = [renderer.frame()]
        walked = walk(
            robots,
            policy,
            steps,
            rng,
            on_frame=lambda: frames.append(renderer.frame()),
            frames=frames_per_step,
        )
    finally:
        renderer.close()
    fps = frames_per_step / robots.params.decision_period
    return write_gif(path, frames, fps=fps), walked
