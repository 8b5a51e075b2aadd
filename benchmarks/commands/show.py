"""Show the gait of a saved controller: its gait diagram, its limit cycle and its attractors.

The controller is a controller.json written by train. The gait and attractors are the kinematic
model's (exact, from its tables), also for a controller learned on the MuJoCo body, which says so;
--physics walks the body itself, with the body's options.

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
    body_params,
    env_options,
    initial_zones,
    model_label,
    output_file,
    saved_controller,
)
from benchmarks.display import attractor_summary, cycle_summary
from benchmarks.physics_video import write_walk_gif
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
        help="also write a GIF of the controller walking the MuJoCo body on its belt (the body's "
        "options where the env is a physics one, else its default physical parameters), "
        "--gait-steps steps from the same start",
    )


def run(args: argparse.Namespace) -> int:
    controller, model, description, env = saved_controller(args, "show")
    gif = None if args.physics is None else output_file(args.physics, "--physics")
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
        params = body_params(env)
        print(
            write_walk_gif(
                gif, model, policy, start, steps=args.gait_steps, seed=args.seed, params=params
            )
        )
    return 0
