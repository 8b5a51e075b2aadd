"""Show the gait of a saved controller: its gait diagram, its limit cycle and its attractors.

The gait and attractors are the kinematic model's (exact, from its tables), also for a controller
learned on the MuJoCo body, which says so; --physics walks the body itself, with the body's
options.

The controller is a controller.json written by train. Its env is the one in the run.json beside
it, unless --env (and its --option) name another variant of the same robot. The controller file
is checked first, then the run.json; an env that the run.json names as 'module:id' is not
imported (a data file never runs code): give it with --env to import its module.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from benchmarks.commands.common import (
    add_controller,
    add_gait,
    body_params,
    env_options,
    initial_zones,
    model_label,
    output_file,
    saved_controller,
)
from benchmarks.display import attractor_summary, cycle_summary
from hexapod_envs.files import gif_file
from hexapod_envs.model import HexapodModel
from hexapod_envs.rendering import policy_gait

HELP = "the gait of a saved controller, in the terminal"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_controller(parser)
    add_gait(parser)
    parser.add_argument(
        "--physics",
        type=Path,
        metavar="GIF",
        help="also write a GIF of the controller walking the MuJoCo body on its belt (the body's "
        "options where the env is a physics one, else its default physical parameters), "
        "--gait-steps steps from the same start",
    )


def run(args: argparse.Namespace) -> int:
    controller, model, description, env = saved_controller(args, "show")
    gif = None if args.physics is None else output_file(args.physics, "--physics")
    if gif is not None:
        try:
            gif_file(gif)
        except ValueError as error:
            raise ValueError(f"--physics {error}") from None
    policy = controller.joint_policy(model)
    start = initial_zones(model, args.init, args.seed)
    print(description)
    label = model_label(env, env_options(args), "the limit cycle, gait and attractors below")
    if label is not None:
        print(label + "; --physics walks the body")
    print(cycle_summary(model, policy, start))
    print(policy_gait(model, policy, start, args.gait_steps))
    print(attractor_summary(model, policy))
    if gif is not None:
        print(
            physics_gif(
                gif,
                model,
                policy,
                start,
                steps=args.gait_steps,
                seed=args.seed,
                params=body_params(env),
            )
        )
    return 0


def physics_gif(
    path: Path,
    model: HexapodModel,
    policy: np.ndarray,
    init,
    *,
    steps: int,
    seed: int,
    params=None,
) -> str:
    """Write a GIF of one robot of ``model``'s variant walking ``policy`` on the MuJoCo body.

    The body has the physical ``params`` (a ``PhysicsParams``; None: the defaults) and walks
    ``steps`` decision steps from ``init``, every draw (``p_fail``) from ``seed``; ``mujoco`` is
    imported only here.

    Returns:
        A line naming the file and what the body walked (its speed and falls in the simulation
        the GIF shows).
    """
    from hexapod_envs.physics import walk_gif

    written, walked = walk_gif(
        path, model, policy, params=params, init=init, steps=steps, seed=seed
    )
    return (
        f"physics: {walked.speed[0]:.2f} clicks/step, {int(walked.falls[0])} falls in {steps} "
        f"steps on the MuJoCo body; the GIF is {written}"
    )
