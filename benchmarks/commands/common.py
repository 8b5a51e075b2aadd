"""What several commands share: the env and its options, learners and their options, budgets,
evaluation, seeds, the gait diagram, and the checks of the files and folders they read and write."""

from __future__ import annotations

import argparse
import os
import textwrap
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from benchmarks.sweep.grid import EVERY_LEARNER, Sweep, parse_value
from benchmarks.sweep.plugins import (
    BUDGET_KEYWORDS,
    env_id,
    hexapod_model_or_none,
    learner_budgets,
    make_env,
    resolve_learner,
    shares_no_tables_by_default,
)
from benchmarks.sweep.results import check_row
from hexapod_envs.field_docs import field_docs
from hexapod_envs.files import read_json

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
    """Add ``--env ID`` and ``-o/--option NAME VALUE`` (repeatable)."""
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


def option_values(items: Sequence[Sequence[str]], flag: str) -> dict[str, list[Any]]:
    """Return the ``NAME VALUE [VALUE ...]`` items of a repeatable ``flag`` as NAME -> its values,
    each parsed (:func:`~benchmarks.sweep.grid.parse_value`); a NAME without a value or given twice
    is a ``ValueError`` naming the flag and the NAME."""
    table: dict[str, list[Any]] = {}
    for name, *texts in items:
        if not texts:
            raise ValueError(f"{flag} {name}: give at least one value")
        if name in table:
            raise ValueError(f"{flag} {name}: given twice")
        table[name] = [parse_value(text) for text in texts]
    return table


def env_options(args: argparse.Namespace) -> dict[str, Any]:
    """Return the ``--option NAME VALUE`` items as option -> value, sorted by name."""
    return {
        name: value for name, (value,) in sorted(option_values(args.option, "--option").items())
    }


def add_field(parser: argparse.ArgumentParser, name: str, *flags: str, **kwargs: Any) -> None:
    """Add a flag for the :class:`Sweep` field ``name``: its docstring is the help; unset, it is
    absent from the namespace (so that a TOML file's value stands), and the help shows Sweep's
    default."""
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
    """Add ``--episodes``, ``--steps``, ``--generations``."""
    for name in BUDGET_KEYWORDS:
        add_field(parser, name, type=count, metavar="N")


def add_evaluation(parser: argparse.ArgumentParser) -> None:
    """Add ``--eval-steps``, ``--eval-rollouts``, ``--curve-points``."""
    for name in ("eval_steps", "eval_rollouts", "curve_points"):
        add_field(parser, name, type=count, metavar="N")


def given(args: argparse.Namespace, names: Sequence[str]) -> dict[str, Any]:
    """Return the fields among ``names`` that were given as flags."""
    return {name: getattr(args, name) for name in names if hasattr(args, name)}


def add_learner_options(parser: argparse.ArgumentParser, several: bool) -> None:
    """Add ``--learner-option [ALGO.]NAME VALUE``, repeatable (``several``: ``VALUE [VALUE
    ...]``)."""
    sweep = " Several values sweep the option: a run per value." if several else ""
    parser.add_argument(
        "--learner-option",
        nargs="+" if several else 2,
        action="append",
        default=[],
        metavar=("NAME", "VALUE"),
        help="a keyword argument of the learner's constructor (e.g. gamma 0.9, share roles, "
        "share null); ALGO.NAME (cooperative_q.gamma) gives it to that learner only. VALUE is "
        f"JSON when it parses, else a string. Repeat for several options.{sweep}",
    )


def learner_option_tables(
    items: Sequence[Sequence[str]], algos: Sequence[str] | None = None
) -> tuple[dict[str, dict[str, Any]], dict[str, dict[str, list[Any]]]]:
    """Return the ``--learner-option`` items as ``(fixed, swept)``: learner -> {option: value} for
    the options given one value, learner -> {option: values} for those given several. An unqualified
    NAME is keyed :data:`EVERY_LEARNER`, or with ``algos`` of one learner, by it; a learner outside
    ``algos`` (when given) or an option given twice is a ``ValueError``."""
    fixed: dict[str, dict[str, Any]] = {}
    swept: dict[str, dict[str, list[Any]]] = {}
    for name, values in option_values(items, "--learner-option").items():
        algo, _, option = name.rpartition(".")
        if not option.isidentifier():
            raise ValueError(f"--learner-option {name}: expected NAME or ALGO.NAME")
        if not algo:
            algo = algos[0] if algos is not None and len(algos) == 1 else EVERY_LEARNER
        if algos is not None and algo not in (*algos, EVERY_LEARNER):
            raise ValueError(f"--learner-option {name}: {algo!r} is not the learner {algos}")
        if option in fixed.get(algo, {}) or option in swept.get(algo, {}):
            raise ValueError(f"--learner-option {name}: given twice")
        if len(values) == 1:
            fixed.setdefault(algo, {})[option] = values[0]
        else:
            swept.setdefault(algo, {})[option] = values
    return fixed, swept


HELP_WIDTH = 79


def learners_help(budget_rule: str) -> str:
    """Return the end of a command's ``--help``: the registered learners, the budget flag each takes
    (``budget_rule`` says how many to give), and what sharing tables means."""
    lines = [
        textwrap.fill(
            "Learners (agents.registry.LEARNERS, or 'module:Class', which imports module and "
            f"runs its code) and the budget each takes; {budget_rule}:",
            HELP_WIDTH,
        )
    ]
    for name, budgets in learner_budgets().items():
        flags = budgets if isinstance(budgets, str) else " or ".join(f"--{b}" for b in budgets)
        lines.append(f"  {name:<15} {flags}")
    share = (
        "Tables: a tabular learner keeps one table per leg unless told to share (the learner's "
        "own default); the paper's legs share one table per role (front, centre, rear), mirrored "
        "legs alike, which learns far faster: --learner-option share roles. A note says so when "
        "share is not given."
    )
    return "\n".join(lines) + "\n\n" + textwrap.fill(share, HELP_WIDTH)


def share_note(algo: str, learner_options: dict[str, Any], env, flag: str) -> str | None:
    """Return a note for a tabular learner left to keep a table per leg on an env whose legs have
    roles (None when ``share`` is given, the env has no roles or the learner shares by default);
    ``flag`` is the option's name on the command line (share, or ALGO.share)."""
    roles = getattr(getattr(env, "unwrapped", env), "roles", None)
    if "share" in learner_options or not roles:
        return None
    if not shares_no_tables_by_default(resolve_learner(algo)):
        return None
    return (
        f"note: {algo} keeps one table per leg (share not given); the paper's legs share a table "
        "per role (front, centre, rear), mirrored legs alike, and learn far faster: "
        f"--learner-option {flag} roles (or {flag} null: a table per leg, without this note)"
    )


def make_hexapod_env(env: str, options: dict[str, Any], command: str):
    """Return ``(env, model)`` of a hexapod env variant; ``ValueError`` for any other env."""
    made = make_env(env, options)
    model = hexapod_model_or_none(made)
    if model is None:
        raise ValueError(f"--env {env!r}: {command} needs a hexapod env (one with a model)")
    return made, model


def body_params(env):
    """Return the MuJoCo body's physical parameters of a physics env (as its options set them); None
    for a kinematic env."""
    robots = getattr(getattr(env, "unwrapped", env), "robots", None)
    params = getattr(robots, "params", None)
    if params is None:
        return None
    from hexapod_envs.physics.params import PhysicsParams

    return params if isinstance(params, PhysicsParams) else None


def model_label(env, options: dict[str, Any], what: str) -> str | None:
    """Return the line that says ``what`` (an analysis) is the kinematic model's, for a physics env
    (naming the body's options given, which it does not read); None for a kinematic env."""
    params = body_params(env)
    if params is None:
        return None
    body = sorted(set(options) & set(params.__dataclass_fields__))
    ignored = f"; the body's options {', '.join(body)} do not enter it" if body else ""
    return (
        f"{what}: of the kinematic model of this variant's legs (zones, basis, coupling), not of "
        f"the MuJoCo body{ignored}"
    )


def add_gait(parser: argparse.ArgumentParser, seed: bool = True) -> None:
    """Add ``--init ZONES`` and ``--gait-steps N``, the start (:func:`initial_zones`) and the
    columns of a gait diagram, and with ``seed`` the ``--seed`` a random start is drawn with
    (without: the command adds a ``--seed`` of its own, which draws it too)."""
    parser.add_argument(
        "--init",
        metavar="ZONES",
        help="the gait diagram's initial zones (default: the env's init; for a random init, a "
        "state drawn with --seed)",
    )
    parser.add_argument(
        "--gait-steps", type=count, default=24, metavar="N", help="columns of the gait diagram"
    )
    if seed:
        add_seed(parser, "seed of the initial state drawn for an env with a random init")


def initial_zones(model, init: str | None, seed: int) -> str:
    """Return the zone string to start a gait diagram from: ``init`` when given, else the env's
    init, else (a random init) a joint state drawn with ``seed``."""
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
    """Return ``path`` if it is an existing file; else the error naming ``what`` and the path."""
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"{what} {path}: no such file")
    if path.is_dir():
        raise IsADirectoryError(f"{what} {path}: is a directory, expected a file")
    return path


def output_directory(path: str | Path, what: str = "--out", files: Sequence[str] = ()) -> Path:
    """Return ``path`` if the files ``files`` can be written in it as a directory (it is one, or can
    be made), checked before the work whose results go there; else the error naming ``what``."""
    path = Path(path)
    if not path.exists():
        _can_be_made(path, what)
        return path
    if not path.is_dir():
        raise NotADirectoryError(f"{what} {path}: exists and is not a directory")
    if not os.access(path, os.W_OK | os.X_OK):
        raise PermissionError(f"{what} {path}: not writable")
    for name in files:
        if (path / name).is_dir():
            raise IsADirectoryError(f"{what} {path}: {path / name} is a directory, not a file")
    return path


def output_file(path: str | Path, what: str) -> Path:
    """Return ``path`` if it can be written as a file (it is one, or can be made), checked before
    the work whose results go there; else the error naming ``what``."""
    path = Path(path)
    if path.is_dir():
        raise IsADirectoryError(f"{what} {path}: is a directory, expected a file")
    if path.exists():
        if not os.access(path, os.W_OK):
            raise PermissionError(f"{what} {path}: not writable")
    else:
        _can_be_made(path, what)
    return path


def _can_be_made(path: Path, what: str) -> None:
    """Raise unless the nearest existing directory above ``path`` is a writable directory."""
    for parent in path.parents:
        if parent.exists():
            if not parent.is_dir():
                raise NotADirectoryError(f"{what} {path}: {parent} is not a directory")
            if not os.access(parent, os.W_OK | os.X_OK):
                raise PermissionError(f"{what} {path}: cannot write in {parent}")
            return


def add_controller(parser: argparse.ArgumentParser) -> None:
    """Add ``CONTROLLER`` and the options that name its env (:func:`saved_controller`)."""
    parser.add_argument(
        "controller",
        metavar="CONTROLLER",
        help="a controller.json, as train writes it; its env is the one in the run.json beside "
        "it (never imported from there: a data file runs no code), unless --env (and its "
        "--option) name another variant of the same robot",
    )
    add_env(parser, required=False)


def saved_controller(args: argparse.Namespace, command: str):
    """Return ``(controller, model, description, env)``: the controller file ``args.controller``
    loaded for its env variant (the run.json beside it, unless ``args.env`` and ``args.option`` name
    one), that variant's ``HexapodModel``, ``"PATH on ENV OPTIONS"`` naming both, and the env.

    The controller file is checked first (:func:`check_controller_file`), then the run.json (a
    results row; an env it names as ``module:id`` is refused, not imported). A missing or
    malformed file is a ``FileNotFoundError`` or ``ValueError`` naming it."""
    from agents.controller import LookupTableController

    path = existing_file(args.controller, "CONTROLLER")
    check_controller_file(path)
    env_name, options = _controller_env(args, path)
    env, model = make_hexapod_env(env_name, options, command)
    try:
        controller = LookupTableController.load(path, env)
    except ValueError as error:
        problem = str(error).removeprefix(f"{path}: ")
        variant = f"{env_name} {options}" if options else env_name
        raise ValueError(f"CONTROLLER {path}: not a controller for {variant}: {problem}") from None
    return controller, model, f"{path} on {env_name} {options or ''}".rstrip(), env


def check_controller_file(path: Path) -> None:
    """Raise ``ValueError`` naming ``path`` as the CONTROLLER unless it holds a lookup-table
    controller (what can be checked before its env is known:
    :meth:`~agents.controller.LookupTableController.read`)."""
    from agents.controller import LookupTableController

    try:
        LookupTableController.read(path)
    except ValueError as error:
        raise ValueError(f"CONTROLLER {error}") from None


def _controller_env(args: argparse.Namespace, path: Path) -> tuple[str, dict]:
    """The controller's env and options: the flags', else the run.json's beside it (beside the
    link, else beside the file a link to a controller points to)."""
    if args.env is not None:
        return args.env, env_options(args)
    if args.option:
        raise ValueError("--option: give --env too")
    places = dict.fromkeys([path.parent / "run.json", path.resolve().parent / "run.json"])
    run_file = next((place for place in places if place.is_file()), None)
    if run_file is None:
        looked = " nor ".join(map(str, places))
        raise FileNotFoundError(
            f"CONTROLLER {path}: no run.json beside it ({looked}: no such file); give the "
            "controller's env with --env"
        )
    row = read_json(run_file, "a run.json written by train")
    try:
        spec = check_row(row)["spec"]
    except ValueError as error:
        raise ValueError(f"{run_file}: not a run.json written by train: {error}") from None
    return env_id(spec["env"], imports=False), spec["env_options"]
