"""Show the gait of a saved controller: its gait diagram, its limit cycle and its attractors.

The controller is a controller.json written by train. Its env is the one in the run.json beside
it, unless --env (and its --option) name another variant of the same robot. The controller file
is checked first, then the run.json; an env that the run.json names as 'module:id' is not
imported (a data file never runs code): give it with --env to import its module.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from benchmarks.commands.common import (
    add_controller,
    add_gait,
    add_seed,
    initial_zones,
    output_file,
    saved_controller,
)
from benchmarks.display import attractor_summary, cycle_summary
from benchmarks.physics_video import write_walk_gif
from hexapod_envs.files import gif_file
from hexapod_envs.rendering import policy_gait

HELP = "the gait of a saved controller, in the terminal"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_controller(parser)
    add_gait(parser)
    add_seed(parser, "seed of the initial state drawn for an env with a random init")
    parser.add_argument(
        "--physics",
        type=Path,
        metavar="GIF",
        help="also write a GIF of the controller walking the MuJoCo body on its belt (default "
        "physical parameters), --gait-steps steps from the same start",
    )


def run(args: argparse.Namespace) -> int:
    controller, model, description = saved_controller(args, "show")
    gif = None if args.physics is None else output_file(args.physics, "--physics")
    if gif is not None:
        try:
            gif_file(gif)
        except ValueError as error:
            raise ValueError(f"--physics {error}") from None
    policy = controller.joint_policy(model)
    start = initial_zones(model, args.init, args.seed)
    print(description)
    print(cycle_summary(model, policy, start))
    print(policy_gait(model, policy, start, args.gait_steps))
    print(attractor_summary(model, policy))
    if gif is not None:
        print(write_walk_gif(gif, model, policy, start, steps=args.gait_steps, seed=args.seed))
    return 0
