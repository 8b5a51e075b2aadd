"""Train one learner on one env variant, evaluate its greedy controller and save it.

Writes, to --out:

    controller.json  the greedy lookup-table controller (hexapod show reads it)
    run.json         the run's spec, metrics and timing (a results row, as sweep writes)
    curve.csv        the learning curve (per episode the return; for the GA, per generation the
                     best fitness), binned to --curve-points points
    curve.png        the same, plotted
    gait.txt         the controller's gait diagram (hexapod envs)

The run is the one a sweep would make for the same learner, variant, budget and seed: the same
seed gives the same controller and metrics.
"""

from __future__ import annotations

import argparse
import csv
import io
import json
from pathlib import Path

from benchmarks.commands.common import (
    DEFAULTS,
    add_budget,
    add_env,
    add_evaluation,
    add_learner_options,
    add_seed,
    count,
    env_options,
    given,
    initial_zones,
    pairs_to_dict,
)
from benchmarks.sweep import plots, runner
from benchmarks.sweep.grid import RunSpec
from benchmarks.sweep.plugins import (
    BUDGETS,
    budget_keywords,
    env_id,
    hexapod_model,
    make_env,
    resolve_learner,
)
from benchmarks.sweep.results import make_row
from hexapod_envs.files import write_atomically
from hexapod_envs.rendering import policy_gait

HELP = "train one learner on one env; save its controller, learning curve and gait"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "algo",
        metavar="ALGO",
        help="the learner: a name in agents.registry.LEARNERS, or 'module:Class'",
    )
    add_env(parser)
    add_budget(parser)
    add_learner_options(parser)
    add_seed(parser, "the run's seed: the learner's and the evaluation's seeds derive from it")
    add_evaluation(parser)
    parser.add_argument(
        "--out", metavar="DIR", help="output directory (default: runs/ENV__ALGO__SEED)"
    )
    parser.add_argument(
        "--gait-steps", type=count, default=24, metavar="N", help="columns of the gait diagram"
    )
    parser.add_argument(
        "--init",
        metavar="ZONES",
        help="the gait diagram's initial zones (default: the env's init; for a random init, a "
        "state drawn with --seed)",
    )


def _budget(algo: str, args: argparse.Namespace) -> dict[str, int]:
    budget = given(args, BUDGETS)
    accepted = budget_keywords(resolve_learner(algo))
    refused = sorted(set(budget) - accepted)
    if refused:
        raise ValueError(
            f"budget: learner {algo!r} takes {sorted(accepted)} in learn(), not {refused}"
        )
    if len(budget) != 1:
        raise ValueError(f"budget: give exactly one of --{', --'.join(sorted(accepted))}")
    return budget


def curve_csv(curve: dict) -> str:
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow([curve["x_label"], curve["y_label"]])
    writer.writerows(zip(curve["x"], curve["y"], strict=True))
    return out.getvalue()


def _write_text(path: Path, text: str) -> None:
    data = text.encode()
    write_atomically(path, lambda file: file.write(data))


def run(args: argparse.Namespace) -> int:
    options = env_options(args)
    spec = RunSpec(
        algo=args.algo,
        env=env_id(args.env),
        env_options=options,
        learner_options=dict(
            sorted(pairs_to_dict(args.learner_option, "--learner-option").items())
        ),
        budget=_budget(args.algo, args),
        seed=args.seed,
        **{
            name: getattr(args, name, getattr(DEFAULTS, name))
            for name in ("eval_steps", "eval_rollouts", "curve_points")
        },
    )
    env = make_env(spec.env, spec.env_options)
    out = Path(args.out or Path("runs") / f"{spec.env.replace('/', '_')}__{spec.algo}__{spec.seed}")
    try:
        learner, curve, train_s = runner.train(spec, progress_bar=True)
    except TypeError as error:
        raise ValueError(f"learner {spec.algo!r}: {error}") from None
    controller = learner.greedy_controller()
    metrics = runner.evaluate(spec, controller, runner.run_seeds(spec.seed)[1])
    row = make_row(spec.key, spec.to_dict(), metrics, curve, {"train_s": train_s})

    controller.save(out / "controller.json")
    _write_text(out / "run.json", json.dumps(row, indent=1))
    _write_text(out / "curve.csv", curve_csv(curve))
    optimum = metrics["optimal_return"] if curve["y_label"] == "return" else None
    figure = plots.training_curve(curve, plots.run_title(spec.to_dict()), optimum)
    plots.save_png(figure, out / "curve.png")
    model = hexapod_model(env)
    if model is not None:
        init = initial_zones(model, args.init, args.seed)
        gait = policy_gait(model, controller.joint_policy(model), init, args.gait_steps)
        _write_text(out / "gait.txt", gait + "\n")
        print(gait)
    for name, value in metrics.items():
        print(f"{name:>14}: {'n/a' if value is None else f'{value:.4g}'}")
    print(f"saved to {out}/")
    return 0
