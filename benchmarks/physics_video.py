"""A controller walking the MuJoCo body on its belt, as a GIF (what ``hexapod show --physics``
writes). ``mujoco`` is imported only when a GIF is asked for."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from hexapod_envs.model import HexapodModel


def write_walk_gif(
    path: str | Path,
    model: HexapodModel,
    policy: np.ndarray,
    init,
    *,
    steps: int,
    seed: int,
    params=None,
) -> str:
    """Write a GIF of one robot of ``model``'s variant on the MuJoCo body (of the physical
    ``params``, a ``PhysicsParams``; None: the defaults) walking the joint ``policy`` for
    ``steps`` decision steps from ``init``, every draw (``p_fail``) from ``seed``; returns a line
    naming the file and what the body walked (its speed and falls in the simulation the GIF
    shows)."""
    from hexapod_envs.physics import walk_gif

    written, walked = walk_gif(
        path, model, policy, params=params, init=init, steps=steps, seed=seed
    )
    return (
        f"physics: {walked.speed[0]:.2f} clicks/step, {int(walked.falls[0])} falls in {steps} "
        f"steps on the MuJoCo body; the GIF is {written}"
    )
