"""Arguments shared by several commands: the env and its options, budgets, evaluation, seeds."""

from __future__ import annotations

import argparse
import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from benchmarks.sweep.grid import Sweep, field_docs, parse_value
from benchmarks.sweep.plugins import BUDGETS, hexapod_model, make_env

DOCS = field_docs(Sweep)
DEFAULTS = Sweep()


def _integer_at_least(low: int):
    """An argparse type: an integer >= ``low``."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            value = None
        if value is None or value < low:
            raise argparse.ArgumentTypeError(f"expected an integer >= {low}, got {text!r}")
        return value

    return parse


count = _integer_at_least(1)
"""An argparse type: an integer >= 1."""
seed = _integer_at_least(0)
"""An argparse type: an integer >= 0."""


def add_seed(parser: argparse.ArgumentParser, help: str, default: int | None = 0) -> None:
    parser.add_argument("--seed", type=seed, default=default, metavar="S", help=help)


def add_env(parser: argparse.ArgumentParser, required: bool = True) -> None:
    """``--env ID`` and ``-o/--option NAME VALUE`` (repeatable)."""
    parser.add_argument("--env", required=required, metavar="ID", help=DOCS["env"])
    parser.add_argument(
        "-o",
        "--option",
        nargs=2,
        action="append",
        default=[],
        metavar=("NAME", "VALUE"),
        help="an env option (any keyword of the env, e.g. zones 4, coupling sparse, p_fail 0.1, "
        'faults \'{"L2": "stuck"}\', max_cycles 50); VALUE is JSON when it parses, else a '
        "string; repeat for several options",
    )


def pairs_to_dict(pairs: Sequence[Sequence[str]], what: str) -> dict[str, Any]:
    """``[(name, value text), ...]`` as a dict of parsed values; a name given twice is an error."""
    options: dict[str, Any] = {}
    for name, text in pairs:
        if name in options:
            raise ValueError(f"{what}: {name!r} given twice")
        options[name] = parse_value(text)
    return options


def env_options(args: argparse.Namespace) -> dict[str, Any]:
    return dict(sorted(pairs_to_dict(args.option, "--option").items()))


def add_field(parser: argparse.ArgumentParser, name: str, *flags: str, **kwargs: Any) -> None:
    """A flag for the :class:`Sweep` field ``name``: its docstring is the help; unset, it is absent
    from the namespace (so that a TOML file's value stands), and the help shows Sweep's default."""
    default = getattr(DEFAULTS, name)
    note = "" if default is None else f" (default: {default})"
    parser.add_argument(
        *(flags or [f"--{name.replace('_', '-')}"]),
        dest=name,
        default=argparse.SUPPRESS,
        help=DOCS[name] + note,
        **kwargs,
    )


def add_budget(parser: argparse.ArgumentParser) -> None:
    """``--episodes``, ``--steps``, ``--generations``."""
    for name in BUDGETS:
        add_field(parser, name, type=count, metavar="N")


def add_evaluation(parser: argparse.ArgumentParser) -> None:
    """``--eval-steps``, ``--eval-rollouts``, ``--curve-points``."""
    for name in ("eval_steps", "eval_rollouts", "curve_points"):
        add_field(parser, name, type=count, metavar="N")


def given(args: argparse.Namespace, names: Sequence[str]) -> dict[str, Any]:
    """The fields among ``names`` that were given as flags."""
    return {name: getattr(args, name) for name in names if hasattr(args, name)}


def add_learner_options(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--learner-option",
        nargs=2,
        action="append",
        default=[],
        metavar=("NAME", "VALUE"),
        help="a keyword argument of the learner's constructor (e.g. gamma 0.9, share roles); "
        "VALUE is JSON when it parses, else a string; repeat for several",
    )


def hexapod_env(env: str, options: dict[str, Any], command: str):
    """``(env, model)`` of a hexapod env variant; ``ValueError`` for any other env."""
    made = make_env(env, options)
    model = hexapod_model(made)
    if model is None:
        raise ValueError(f"--env {env!r}: {command} needs a hexapod env (one with a model)")
    return made, model


def initial_zones(model, init: str | None, seed: int) -> str:
    """The zone string to start a gait diagram from: ``init`` when given, else the env's init,
    else (a random init) a joint state drawn with ``seed``."""
    import numpy as np

    if init is not None:
        start = model.parse_init(init, "--init")
        if start is None:
            raise ValueError("--init: expected a zone string such as BCBCBC, got 'random'")
    elif model.init is not None:
        start = model.init
    else:
        start = model.hold_lifted(
            np.random.default_rng(seed).integers(0, model.n_zones, size=model.n_legs)
        )
    return model.discretization.format(start)


def existing_file(path: str | Path, what: str) -> Path:
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"{what} {path}: no such file")
    if path.is_dir():
        raise IsADirectoryError(f"{what} {path}: is a directory, expected a file")
    return path


def output_directory(path: str | Path, what: str = "--out") -> Path:
    """``path`` as a directory to write into, checked before any work: ``NotADirectoryError``
    when it, or the nearest of its parents that exists, is not a directory."""
    out = Path(path)
    existing = next(p for p in (out, *out.parents) if p.exists())
    if existing == out and not out.is_dir():
        raise NotADirectoryError(f"{what} {out}: exists and is not a directory")
    if not existing.is_dir():
        raise NotADirectoryError(f"{what} {out}: {existing} is not a directory")
    return out


def _controller_env(args: argparse.Namespace, path: Path) -> tuple[str, dict]:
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


def add_controller(parser: argparse.ArgumentParser) -> None:
    """``CONTROLLER`` and the options that name its env (:func:`saved_controller`)."""
    parser.add_argument(
        "controller",
        metavar="CONTROLLER",
        help="a controller.json, as train writes it; its env is the one in the run.json beside "
        "it, unless --env (and its --option) name another variant of the same robot",
    )
    add_env(parser, required=False)


def saved_controller(args: argparse.Namespace, command: str):
    """``(controller, model, description)``: the controller file ``args.controller`` loaded for
    its env variant (the run.json beside it, unless ``args.env`` and ``args.option`` name one),
    that variant's ``HexapodModel``, and ``"PATH on ENV OPTIONS"`` naming both.

    A missing or malformed controller or run.json is a ``FileNotFoundError`` or ``ValueError``
    naming the file."""
    from agents.controller import LookupTableController

    path = existing_file(args.controller, "CONTROLLER")
    env_name, options = _controller_env(args, path)
    env, model = hexapod_env(env_name, options, command)
    try:
        controller = LookupTableController.load(path, env)
    except ValueError as error:
        raise ValueError(f"CONTROLLER {error}") from None
    return controller, model, f"{path} on {env_name} {options or ''}".rstrip()
