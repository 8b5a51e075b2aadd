"""Show the gait of a saved controller: its gait diagram, its limit cycle and its attractors.

The controller is a controller.json written by train. Its env is the one in the run.json beside
it, unless --env (and its --option) name another variant of the same robot.
"""

from __future__ import annotations

import argparse
import json

from benchmarks.commands.common import (
    add_env,
    add_seed,
    count,
    env_options,
    existing_file,
    hexapod_env,
    initial_zones,
)
from benchmarks.display import attractor_summary, cycle_summary
from hexapod_envs.rendering import policy_gait

HELP = "the gait of a saved controller, in the terminal"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("controller", metavar="CONTROLLER", help="a controller.json")
    add_env(parser, required=False)
    parser.add_argument(
        "--init",
        metavar="ZONES",
        help="the initial zones (default: the env's init; for a random init, a state drawn "
        "with --seed)",
    )
    parser.add_argument(
        "--steps", type=count, default=24, metavar="N", help="columns of the gait diagram"
    )
    add_seed(parser, "seed of the initial state drawn for an env with a random init")


def _env_of(args: argparse.Namespace, path) -> tuple[str, dict]:
    if args.env is not None:
        return args.env, env_options(args)
    if args.option:
        raise ValueError("--option: give --env too")
    run_file = path.parent / "run.json"
    if not run_file.exists():
        raise FileNotFoundError(f"{run_file}: no such file; give the controller's env with --env")
    try:
        spec = json.loads(run_file.read_text())["spec"]
        return spec["env"], spec["env_options"]
    except (json.JSONDecodeError, KeyError, TypeError):
        raise ValueError(f"{run_file}: not a run.json written by train") from None


def run(args: argparse.Namespace) -> int:
    from agents.controller import LookupTableController

    path = existing_file(args.controller, "CONTROLLER")
    env_name, options = _env_of(args, path)
    env, model = hexapod_env(env_name, options, "show")
    try:
        controller = LookupTableController.load(path, env)
    except (json.JSONDecodeError, UnicodeDecodeError, KeyError, TypeError):
        raise ValueError(f"CONTROLLER {path}: not a controller file") from None
    policy = controller.joint_policy(model)
    start = initial_zones(model, args.init, args.seed)
    print(f"{path} on {env_name} {options or ''}".rstrip())
    print(cycle_summary(model, policy, start))
    print(policy_gait(model, policy, start, args.steps))
    print(attractor_summary(model, policy))
    return 0
