"""Train one learner on one env variant, evaluate its greedy controller and save it.

Writes, to --out:

    controller.json  the greedy lookup-table controller (hexapod show reads it)
    run.json         the run's results row, as a sweep writes it (hexapod report reads it)
    curve.csv        the learning curve (per episode the return; for the GA, per generation the
                     best fitness), binned to --curve-points points
    curve.png        the same, plotted
    gait.txt         the controller's gait diagram (hexapod envs)

The run is the one a sweep would make for the same learner, variant, budget and seed: the same
seed gives the same controller and metrics. Exactly one budget is required: the one the learner's
learn() takes (listed below). Every input and --out are checked before training starts.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from benchmarks.commands.common import (
    DEFAULTS,
    add_budget,
    add_env,
    add_evaluation,
    add_gait,
    add_learner_options,
    add_seed,
    env_options,
    given,
    initial_zones,
    learner_option_tables,
    learners_help,
    output_directory,
    share_note,
)
from benchmarks.files import write_csv, write_json, write_text
from benchmarks.sweep import plots, runner
from benchmarks.sweep.grid import RunSpec
from benchmarks.sweep.plugins import (
    BUDGET_KEYWORDS,
    budget_keywords,
    env_id,
    greedy_controller,
    hexapod_model_or_none,
    make_env,
    resolve_learner,
    resolved_options,
)

HELP = "train one learner on one env; save its controller, learning curve and gait"

FILES = ("controller.json", "run.json", "curve.csv", "curve.png", "gait.txt")


def epilog() -> str:
    """Return the end of ``--help``: the learners and their budgets, and sharing."""
    return learners_help("exactly one is required")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--algo",
        required=True,
        metavar="ALGO",
        help="the learner: a name in agents.registry.LEARNERS (listed below), or 'module:Class'",
    )
    add_env(parser)
    add_budget(parser)
    add_learner_options(parser, several=False)
    add_seed(parser, "the run's seed: the learner's and the evaluation's seeds derive from it")
    add_evaluation(parser)
    parser.add_argument(
        "--out", metavar="DIR", help="output directory (default: runs/ENV__ALGO__SEED)"
    )
    add_gait(parser, seed=False)


def _budget(algo: str, args: argparse.Namespace) -> dict[str, int]:
    budget = given(args, BUDGET_KEYWORDS)
    accepted = budget_keywords(resolve_learner(algo))
    refused = sorted(set(budget) - accepted)
    if refused:
        raise ValueError(
            f"budget: learner {algo!r} takes {sorted(accepted)} in learn(), not {refused}"
        )
    if len(budget) != 1:
        raise ValueError(f"budget: give exactly one of --{', --'.join(sorted(accepted))}")
    return budget


def walked_gait(spec: RunSpec, controller, init: str, steps: int) -> str:
    """Return the gait diagram of ``controller`` walking ``steps`` steps of the run's env from
    ``init`` (its episode seeded with the run's seed): what the tables do in that env, physics
    included."""
    options = {**spec.env_options, "max_cycles": steps}
    env = make_env(spec.env, options, render_mode="ansi")
    observations, _ = env.reset(seed=spec.seed, options={"init": init})
    while env.agents:
        observations, *_ = env.step(controller.act(observations))
    diagram = env.render()
    env.close()
    return diagram


def run(args: argparse.Namespace) -> int:
    fixed, _ = learner_option_tables(args.learner_option, [args.algo])
    spec = RunSpec(
        algo=args.algo,
        env=env_id(args.env),
        env_options=env_options(args),
        learner_options=resolved_options(resolve_learner(args.algo), fixed.get(args.algo, {})),
        budget=_budget(args.algo, args),
        seed=args.seed,
        **{
            name: getattr(args, name, getattr(DEFAULTS, name))
            for name in ("eval_steps", "eval_rollouts", "curve_points")
        },
    )
    out = output_directory(
        args.out or Path("runs") / f"{spec.env.replace('/', '_')}__{spec.algo}__{spec.seed}",
        "--out",
        FILES,
    )
    env, learner = runner.build(spec)
    model = hexapod_model_or_none(env)
    init = None if model is None else initial_zones(model, args.init, args.seed)
    note = share_note(spec.algo, fixed.get(args.algo, {}), env, "share")  # as given
    if note:
        print(f"hexapod train: {note}", file=sys.stderr)
    learner, curve, train_s = runner.learn(spec, env, learner, progress_bar=True)
    controller = greedy_controller(spec.algo, learner, env)
    row = runner.results_row(spec, controller, curve, train_s)
    metrics = row["metrics"]

    controller.save(out / "controller.json")
    write_json(out / "run.json", row)
    write_csv(
        out / "curve.csv",
        [curve["x_label"], curve["y_label"]],
        zip(curve["x"], curve["y"], strict=True),
    )
    optimum = metrics["optimal_return"] if curve["y_label"] == "return" else None
    figure = plots.training_curve(curve, plots.run_title(spec.to_dict()), optimum)
    plots.save_png(figure, out / "curve.png")
    if model is not None:
        gait = walked_gait(spec, controller, init, args.gait_steps)
        write_text(out / "gait.txt", gait + "\n")
        print(gait)
    for name, value in metrics.items():
        print(f"{name:>14}: {'n/a' if value is None else f'{value:.4g}'}")
    if None in metrics.values():
        why = runner.optimum_missing(spec.env, spec.env_options)
        print(f"{'n/a':>14}: {why or 'a ratio to an optimum that is not positive'}")
    print(f"saved to {out}/; next: hexapod show {out / 'controller.json'}")
    return 0
