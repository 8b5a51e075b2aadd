"""Show the gait of a saved controller: its gait diagram, its limit cycle and its attractors.

The controller is a controller.json written by train. Its env is the one in the run.json beside
it, unless --env (and its --option) name another variant of the same robot. The controller file
is checked first, then the run.json; an env that the run.json names as 'module:id' is not
imported (a data file never runs code): give it with --env to import its module.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from benchmarks.commands.common import (
    add_env,
    add_gait_steps,
    add_seed,
    env_options,
    existing_file,
    initial_zones,
    make_hexapod_env,
)
from benchmarks.display import attractor_summary, cycle_summary
from benchmarks.sweep.plugins import env_id
from benchmarks.sweep.results import check_row
from hexapod_envs import validation as check
from hexapod_envs.rendering import policy_gait

HELP = "the gait of a saved controller, in the terminal"

LOAD_ERRORS = (ValueError, TypeError, KeyError, AttributeError, OverflowError)
"""What loading a malformed controller file may raise: reported as the file's problem."""

MAX_ACTION = 2**63
"""Action indices are int64: no table entry reaches this."""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("controller", metavar="CONTROLLER", help="a controller.json")
    add_env(parser, required=False)
    parser.add_argument(
        "--init",
        metavar="ZONES",
        help="the initial zones (default: the env's init; for a random init, a state drawn "
        "with --seed)",
    )
    add_gait_steps(parser)
    add_seed(parser, "seed of the initial state drawn for an env with a random init")


def check_controller_file(path: Path) -> None:
    """Raise ``ValueError`` naming ``path`` unless it is JSON with a lookup-table controller's
    format and version and tables of action indices (what can be checked before its env is
    known; whether the tables fit the env is the controller's ``load``'s to check)."""
    from agents.controller import FORMAT, FORMAT_VERSION

    try:
        data = json.loads(path.read_bytes())
    except (json.JSONDecodeError, UnicodeDecodeError) as error:
        raise ValueError(f"CONTROLLER {path}: not a controller file (not JSON: {error})") from None
    check.file_format(f"CONTROLLER {path}", data, FORMAT, FORMAT_VERSION)
    tables = check.mapping(f"CONTROLLER {path}: tables", data.get("tables"))
    for key, table in tables.items():
        if not isinstance(table, list) or not all(
            check.is_integer(action) and 0 <= action < MAX_ACTION for action in table
        ):
            raise ValueError(
                f"CONTROLLER {path}: tables.{key}: expected a list of action indices (integers "
                f"from 0), got {table!r:.60}"
            )


def _env_of(args: argparse.Namespace, path: Path) -> tuple[str, dict]:
    """The controller's env and options: the flags', else the run.json's beside it (whose env
    is never imported)."""
    if args.env is not None:
        return env_id(args.env), env_options(args)
    if args.option:
        raise ValueError("--option: give --env too")
    run_file = path.parent / "run.json"
    if not run_file.is_file():
        raise FileNotFoundError(f"{run_file}: no such file; give the controller's env with --env")
    try:
        spec = check_row(json.loads(run_file.read_bytes()))["spec"]
    except (json.JSONDecodeError, UnicodeDecodeError):
        raise ValueError(f"{run_file}: not a run.json written by train (not JSON)") from None
    except ValueError as error:
        raise ValueError(f"{run_file}: not a run.json written by train: {error}") from None
    return env_id(spec["env"], imports=False), spec["env_options"]


def run(args: argparse.Namespace) -> int:
    from agents.controller import LookupTableController

    path = existing_file(args.controller, "CONTROLLER")
    check_controller_file(path)
    env_name, options = _env_of(args, path)
    env, model = make_hexapod_env(env_name, options, "show")
    try:
        controller = LookupTableController.load(path, env)
    except LOAD_ERRORS as error:
        problem = str(error).removeprefix(f"{path}: ")
        variant = f"{env_name} {options}" if options else env_name
        raise ValueError(f"CONTROLLER {path}: not a controller for {variant}: {problem}") from None
    policy = controller.joint_policy(model)
    start = initial_zones(model, args.init, args.seed)
    print(f"{path} on {env_name} {options or ''}".rstrip())
    print(cycle_summary(model, policy, start))
    print(policy_gait(model, policy, start, args.gait_steps))
    print(attractor_summary(model, policy))
    return 0
