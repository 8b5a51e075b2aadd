"""The physics section: the paper's controllers and learners on the MuJoCo body beside the kinematic
model (the body: docs/design.md §8 and the README's "Physics").

- The tripods: the DP optimum's tripod (Kafka, from BCBCBC) and φ_tripod (Figure 3's controller,
  Cruse, from Figure 3's random initial condition) walked on the model and on the body: their
  speed, falls, the step from which they walk the tripod cycle, and their gait diagrams as the body
  measures the zones; a GIF of the DP tripod on the belt.
- Learned on the body: the paper's Kafka experiment (300 episodes of 10 steps from BCBCBC, shared
  role tables, the paper's linear p_explore) on ``KafkaPhysics`` for every tabular learner,
  batched over seeds: the baselines' runs (same learner seeds and options), on the body.
- Learned on the model: the baselines' tabular runs, learned again as the baselines learn them (the
  same seeds give the same tables), walked on the body; random tables give the floor.
- Agreement: :func:`hexapod_envs.physics.measure_agreement` for 3 and 4 zones.

Every controller is scored on both: exactly on the model (:mod:`benchmarks.reproduce.scoring`), by
rollouts on the body (:mod:`benchmarks.reproduce.body`), against the model's DP optimum.
"""

from __future__ import annotations

import dataclasses
import itertools
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from agents.registry import TABULAR_LEARNERS
from benchmarks.files import write_csv, write_text
from benchmarks.reproduce import baselines, body, figure3, scoring
from benchmarks.reproduce.gait_png import GaitPanel, gait_figure
from benchmarks.reproduce.jobs import Job
from benchmarks.reproduce.kafka import HORIZON, START, STEPS, random_controller
from benchmarks.reproduce.kafka_run import LEARNER_OPTIONS
from benchmarks.reproduce.markdown import table
from benchmarks.reproduce.training import kafka_spec
from benchmarks.sweep import plots, runner
from benchmarks.sweep.aggregate import mean_interval, runs_of
from benchmarks.sweep.plugins import env_id
from benchmarks.sweep.results import make_row
from hexapod_envs import cruse_v0, kafka_v0

FILES = {
    "table": "physics.md",
    "runs": "physics_runs.csv",
    "scores": "physics_scores.png",
    "curves": "physics_curves.png",
    "gaits": "physics_gaits.txt",
    "gait_kafka": "physics_gait_kafka.png",
    "gait_cruse": "physics_gait_cruse.png",
    "gif": "physics_tripod.gif",
}
GIF = {"frames_per_step": 4, "width": 320, "height": 240}
"""The GIF's frames: 8 steps of these are about 340 KB."""
ROLLOUTS = 5
"""Seeded rollouts per controller on a body that draws random numbers (one otherwise)."""
MODEL, BODY = "the model", "the body"
"""Where a controller learned, and where it is scored."""
SCORED = ("return_ratio", "speed", "fall_rate")
"""The metrics compared on the model and on the body."""
TRIPOD = "the DP tripod"
PHI_TRIPOD = "φ_tripod"

IMPORT_COST = 0.5
"""Estimated CPU seconds of importing MuJoCo and compiling the body in a worker."""
BODY_STEP_COST = 1.25e-3
"""Estimated CPU seconds of one robot's decision step on the body (resets included)."""
LEARNER_COST = 1.8
"""Estimated CPU seconds of a learner's own work in a batched run of the paper's 3000 steps."""
PAIR_COST = 3.1e-3
"""Estimated CPU seconds of one pair of measure_agreement (a reset, a settle and a step)."""
FRAME_COST = 0.025
"""Estimated CPU seconds of one GIF frame (rendered and encoded)."""


def body_spec(name: str, seed: int, steps: int, long_run_steps: int):
    """The baselines' run of ``name`` with ``seed`` (:func:`kafka_spec`), on ``KafkaPhysics``."""
    spec = kafka_spec(name, LEARNER_OPTIONS, seed, steps, long_run_steps)
    return dataclasses.replace(spec, env=env_id("KafkaPhysics"))


def rollouts_for(model) -> int:
    """Rollouts per controller on the body of ``model``: one when it draws no random numbers."""
    return ROLLOUTS if body.draws_random(model) else 1


def jobs(effort, seed: int, seeds: int, out: Path) -> list[Job]:
    """The stage's jobs at ``effort`` (none for a part it sets to 0)."""
    jobs = []
    steps, long_run, walk = effort.steps, effort.long_run_steps, effort.body_steps
    n = effort.physics_seeds
    for name in TABULAR_LEARNERS if n else ():
        cost = IMPORT_COST + LEARNER_COST * steps / STEPS + n * (steps + walk) * BODY_STEP_COST
        last = "" if n == 1 else f"-{seed + n - 1}"
        label = f"{plots.learner_name(name)} learned on the body, seed {seed}{last}"
        jobs.append(
            Job(
                label,
                f"{__name__}:learned_on_body",
                (name, seed, n, steps, long_run, walk),
                cost,
            )
        )
    m = min(seeds, effort.transfer_seeds)
    if m:
        learning = sum(
            baselines.cost(kafka_spec(name, LEARNER_OPTIONS, seed, steps, long_run), m) * m
            for name in TABULAR_LEARNERS
        )
        cost = IMPORT_COST + learning + (len(TABULAR_LEARNERS) + 1) * m * walk * BODY_STEP_COST
        label = f"the baselines' tables on the body, seed {seed}-{seed + m - 1}"
        jobs.append(
            Job(label, f"{__name__}:learned_on_model", (seed, m, steps, long_run, walk), cost)
        )
    pairs = effort.agreement_pairs
    for zones in (3, 4) if pairs else ():
        label = f"the model against the body, {zones} zones, {pairs} pairs"
        cost = IMPORT_COST + pairs * PAIR_COST
        jobs.append(Job(label, f"{__name__}:agreement", (zones, pairs, seed), cost))
    if effort.gif_steps:
        frames = effort.gif_steps * GIF["frames_per_step"] + 1
        jobs.append(
            Job(
                "a GIF of the DP tripod on the belt",
                f"{__name__}:tripod_gif",
                (effort.gif_steps, str(out)),
                IMPORT_COST + frames * FRAME_COST,
            )
        )
    return jobs


def _rows(specs, controllers, curves, model, body_steps: int) -> list[dict[str, Any]]:
    """A sweep row per controller (its scores on the body as ``metrics``) with its exact scores on
    the model as ``model_metrics``: 10-step episodes from BCBCBC, long runs of ``body_steps`` on
    both (the specs' ``eval_steps`` are the baselines', which these runs are)."""
    on_model = scoring.score(model, controllers, HORIZON, body_steps)
    on_body = body.score(model, controllers, HORIZON, body_steps, rollouts=rollouts_for(model))
    return [
        {**make_row(spec.key, spec.to_dict(), b, curve, {}), "model_metrics": m}
        for spec, curve, m, b in zip(specs, curves, on_model, on_body, strict=True)
    ]


def learned_on_body(
    name: str, seed: int, n: int, steps: int, long_run_steps: int, body_steps: int
) -> dict[str, Any]:
    """The paper's experiment for tabular learner ``name`` on the body, seeds ``seed ..
    seed + n - 1``, learned in one batch: ``{"rows": a row per seed}`` (:func:`_rows`)."""
    specs = [body_spec(name, s, steps, long_run_steps) for s in range(seed, seed + n)]
    trained, _ = runner.train_batch(specs)
    controllers = [learner.greedy_controller() for learner, _ in trained]
    curves = [curve for _, curve in trained]
    model = kafka_v0.parallel_env().model  # KafkaPhysics is the Kafka preset on the body
    return {"rows": _rows(specs, controllers, curves, model, body_steps)}


def learned_on_model(
    seed: int, n: int, steps: int, long_run_steps: int, body_steps: int
) -> dict[str, Any]:
    """The baselines' runs of every tabular learner, seeds ``seed .. seed + n - 1``, learned as
    the baselines learn them, and random tables of the same seeds: ``{"rows": a row each}``
    (:func:`_rows`)."""
    model = kafka_v0.parallel_env().model
    rows = []
    for name in TABULAR_LEARNERS:
        specs = [
            kafka_spec(name, LEARNER_OPTIONS, s, steps, long_run_steps)
            for s in range(seed, seed + n)
        ]
        trained, _ = runner.train_batch(specs)
        controllers = [learner.greedy_controller() for learner, _ in trained]
        rows += _rows(specs, controllers, [curve for _, curve in trained], model, body_steps)
    randoms = baselines.random_specs(seed, n, long_run_steps)
    controllers = [random_controller(spec.seed) for spec in randoms]
    empty = runner.episode_curve(None, [], 0)
    return {"rows": rows + _rows(randoms, controllers, [empty] * n, model, body_steps)}


def agreement(zones: int, pairs: int, seed: int) -> dict[str, Any]:
    """:func:`~hexapod_envs.physics.measure_agreement` over ``pairs`` pairs drawn from ``seed``
    (one robot at a time: one thread), with the agreement that independent falls at the same two
    rates would have (``chance``): ``{"agreement": {"N zones": figures}}``."""
    from hexapod_envs import HexapodConfig, HexapodModel
    from hexapod_envs.physics import measure_agreement

    measured = measure_agreement(
        HexapodModel(HexapodConfig(zones=zones)), pairs=pairs, seed=seed, batch=1
    )
    figures = {**dataclasses.asdict(measured), "chance": measured.chance}
    return {"agreement": {f"{zones} zones": figures}}


def tripod_gif(steps: int, out: str) -> dict[str, Any]:
    """Write the GIF of the DP tripod walking ``steps`` steps from BCBCBC: ``{"files": [it]}``."""
    from hexapod_envs.physics import walk_gif

    model, solution = _dp_tripod()
    walk_gif(Path(out) / FILES["gif"], model, solution.policy, steps=steps, **GIF)
    return {"files": [FILES["gif"]]}


def _dp_tripod():
    """Kafka's model and its DP optimum (whose joint policy is the tripod from BCBCBC)."""
    from hexapod_envs.analysis import solve_average_reward

    model = kafka_v0.parallel_env().model
    return model, solve_average_reward(model)


# -- the tripods, walked when the stage finishes (φ_tripod is Figure 3's) ---------------------
def walks(figure3_data: dict, steps: int, out: Path) -> list[dict[str, Any]]:
    """The DP tripod and φ_tripod, each walked ``steps`` steps on the model and on the body: their
    numbers, gait diagrams and the model they walk."""
    from agents.controller import LookupTableController
    from hexapod_envs.analysis import optimal_gain

    kafka, optimum = _dp_tripod()
    cruse_env = cruse_v0.parallel_env()
    phi = LookupTableController.load(out / figure3.FILES["controller"], cruse_env)
    return [
        _walk(TRIPOD, kafka, optimum.policy, START, steps, optimum.gain_from()),
        _walk(
            PHI_TRIPOD,
            cruse_env.model,
            phi.joint_policy(cruse_env.model),
            figure3_data["initial_condition"],
            steps,
            optimal_gain(cruse_env.model),
        ),
    ]


def _walk(
    name: str, model, policy: np.ndarray, start: str, steps: int, gain: float
) -> dict[str, Any]:
    """One joint policy walked on the model and on the body from ``start``: per place, its speed,
    falls, greedy return (the first :data:`HORIZON` steps, over the best from ``start``), the step
    from which it walks the tripod cycle (None: not at the end) and its first
    :data:`figure3.GAIT_STEPS` steps as a gait diagram; ``gain`` (the model's optimal gain, from
    its ``init``) as ``optimal_gain``."""
    from hexapod_envs.analysis import best_return, tripod_cycle
    from hexapod_envs.rendering import gait_diagram

    policies, cycle = policy[None], tripod_cycle(model)
    best = best_return(model, start, HORIZON)
    out: dict[str, Any] = {"name": name, "start": start, "steps": steps, "model": model}
    out["optimal_gain"] = gain
    columns = slice(0, figure3.GAIT_STEPS + 1)
    for where, walked in (
        (MODEL, body.model_walk(model, policies, steps, start)),
        (BODY, body.walk_policies(model, policies, steps, init=start)),
    ):
        fallen = np.r_[False, walked.fallen[:, 0]]
        out[where] = {
            "speed": float(walked.clicks.mean()),
            "falls": int(walked.fallen.sum()),
            "return": float(walked.reward[:HORIZON].sum()),
            "return_ratio": float(walked.reward[:HORIZON].sum() / best),
            "tripod_from": settled(walked.states[:, 0], cycle),
            "gait": gait_diagram(
                model.discretization,
                model.morphology.names,
                model.decode_state(walked.states[columns, 0]),
                odometer=float(walked.clicks[: figure3.GAIT_STEPS].sum()),
                fallen=fallen[columns],
            ),
        }
    return out


def settled(states: np.ndarray, cycle: np.ndarray) -> int | None:
    """The first step from which ``states`` stay on ``cycle`` to the end (None: not at the end)."""
    on = np.isin(states, cycle)
    if not on[-1]:
        return None
    off = np.flatnonzero(~on)
    return int(off[-1] + 1) if off.size else 0


# -- summaries -------------------------------------------------------------------------------------
def learned_on(row: dict) -> str:
    return BODY if plots.env_name(row["spec"]["env"]) == "KafkaPhysics" else MODEL


def summarise(rows: Sequence[dict], seed: int) -> list[dict[str, Any]]:
    """A line per learner and where it learned (random tables first, then the learners in
    :data:`TABULAR_LEARNERS` order, on the model before on the body): seeds, and per metric of
    :data:`SCORED` its mean and bootstrap interval over seeds on the model and on the body."""
    rng = np.random.default_rng(seed)
    groups: dict[tuple[str, str], list[dict]] = {}
    order = [baselines.RANDOM, *TABULAR_LEARNERS]
    for row in sorted(rows, key=lambda r: (order.index(r["spec"]["algo"]), learned_on(r) == BODY)):
        where = "-" if row["spec"]["algo"] == baselines.RANDOM else learned_on(row)
        groups.setdefault((row["spec"]["algo"], where), []).append(row)
    lines = []
    for (name, where), members in groups.items():
        line: dict[str, Any] = {"learner": name, "learned_on": where, "seeds": len(members)}
        for scored, key in ((MODEL, "model_metrics"), (BODY, "metrics")):
            values = np.array([[m[key][metric] for metric in SCORED] for m in members])
            mean, low, high = mean_interval(values, rng, baselines.CONFIDENCE)
            line[scored] = {
                metric: {"mean": float(mean[i]), "low": float(low[i]), "high": float(high[i])}
                for i, metric in enumerate(SCORED)
            }
        lines.append(line)
    return lines


RANKINGS = ((MODEL, MODEL), (MODEL, BODY), (BODY, BODY))
"""The rankings compared: (where the tables learned, where they are scored)."""


def rankings(lines: Sequence[dict]) -> list[dict[str, Any]]:
    """The learners by mean greedy return, best first, for each of :data:`RANKINGS` that has
    lines: ``{"learned_on", "scored_on", "order"}``; and ``swaps``, the pairs of learners ranked
    the other way round than in the first ranking, each with whether their bootstrap intervals
    there overlap (then the swap is within the noise of the seeds)."""
    out = []
    for where, scored in RANKINGS:
        chosen = {line["learner"]: line for line in lines if line["learned_on"] == where}
        if not chosen:
            continue
        order = sorted(chosen, key=lambda name: -chosen[name][scored]["return_ratio"]["mean"])
        swaps = []
        for above, below in itertools.combinations(out[0]["order"] if out else order, 2):
            if order.index(above) > order.index(below):
                a, b = (chosen[name][scored]["return_ratio"] for name in (above, below))
                overlap = a["low"] <= b["high"] and b["low"] <= a["high"]
                swaps.append({"learners": [below, above], "intervals_overlap": overlap})
        out.append({"learned_on": where, "scored_on": scored, "order": order, "swaps": swaps})
    return out


def _cell(summary: dict[str, float], digits: int) -> str:
    return baselines.cell((summary["mean"], summary["low"], summary["high"]), digits)


def markdown(lines: Sequence[dict], tripod: dict) -> str:
    """The comparison table: the DP tripod's policy, then each line of :func:`summarise`."""
    header = [
        "learner",
        "learned on",
        "seeds",
        "greedy 10-step return / optimum: model",
        "body",
        "long-run speed (clicks/step): model",
        "body",
        "falls per step: model",
        "body",
    ]
    reference = ["DP optimum's policy (the tripod)", "-", "-"] + [
        f"{tripod[where][metric] / (tripod['steps'] if metric == 'falls' else 1):.{digits}f}"
        for metric, digits in (("return_ratio", 3), ("speed", 2), ("falls", 3))
        for where in (MODEL, BODY)
    ]
    cells = [reference]
    for line in lines:
        cells.append(
            [plots.learner_name(line["learner"]), line["learned_on"], line["seeds"]]
            + [
                _cell(line[scored][metric], 3 if metric != "speed" else 2)
                for metric in SCORED
                for scored in (MODEL, BODY)
            ]
        )
    return table(header, cells, align="llrllllll")


def runs_table(rows: Sequence[dict]) -> tuple[list[str], list[list]]:
    """Every controller on a line: learner, where it learned, seed, its scores on both."""
    header = ["learner", "learned_on", "seed"]
    header += [f"{metric}_{where}" for metric in scoring.METRICS for where in ("model", "body")]
    body_rows = [
        [row["spec"]["algo"], learned_on(row), row["spec"]["seed"]]
        + [row[key][metric] for metric in scoring.METRICS for key in ("model_metrics", "metrics")]
        for row in rows
    ]
    return header, body_rows


def scores_figure(lines: Sequence[dict], tripod: dict):
    """Per learner, its mean greedy return and long-run speed (bootstrap intervals) as learned on
    the model or the body and scored on the model or the body; the DP optimum on the model, and
    its policy on the body, as lines."""
    from matplotlib.figure import Figure

    names = list(dict.fromkeys(line["learner"] for line in lines))
    kinds = [(MODEL, MODEL), (MODEL, BODY), (BODY, BODY), (BODY, MODEL)]
    kinds = [k for k in kinds if any(line["learned_on"] in (k[0], "-") for line in lines)]
    figure = Figure(figsize=(10.0, 4.8), layout="constrained")
    axes = figure.subplots(1, 2)
    width = 0.8 / len(kinds)
    for ax, metric, best, on_body in (
        (axes[0], "return_ratio", 1.0, tripod[BODY]["return_ratio"]),
        (axes[1], "speed", tripod["optimal_gain"], tripod[BODY]["speed"]),
    ):
        for k, (where, scored) in enumerate(kinds):
            x, mean, error = [], [], []
            for i, name in enumerate(names):
                line = next(
                    (
                        ln
                        for ln in lines
                        if ln["learner"] == name and ln["learned_on"] in (where, "-")
                    ),
                    None,
                )
                if line is None or (line["learned_on"] == "-" and where == BODY):
                    continue
                s = line[scored][metric]
                x.append(i - 0.4 + width * (k + 0.5))
                mean.append(s["mean"])
                error.append([s["mean"] - s["low"], s["high"] - s["mean"]])
            ax.bar(
                x,
                mean,
                width,
                yerr=np.array(error).T.reshape(2, -1) if error else None,
                label=f"learned on {where}, on {scored}",
                capsize=2,
            )
        ax.axhline(best, **plots.OPTIMUM_STYLE, label="the DP optimum on the model")
        ax.axhline(on_body, color="tab:red", linestyle=":", label="its policy on the body")
        ax.set_xticks(
            range(len(names)),
            [plots.learner_name(n) for n in names],
            rotation=25,
            ha="right",
            fontsize=8,
        )
        ax.set_ylabel(plots.METRIC_LABELS[metric])
    figure.legend(
        *axes[0].get_legend_handles_labels(),
        loc="outside lower center",
        ncol=3,
        fontsize=8,
        frameon=False,
    )
    figure.suptitle(
        "Kafka: the tabular learners on the kinematic model and on the MuJoCo body", fontsize=11
    )
    return figure


def curves_figure(rows: Sequence[dict], tripod: dict, seed: int):
    """The learning curves on the body (:func:`plots.learning_curves`), with the DP tripod's
    episode return on the body beside the model's optimum."""
    figure = plots.learning_curves(runs_of(rows), seed)
    ax = figure.axes[0]
    ax.axhline(
        tripod[BODY]["return"],
        color="tab:red",
        linestyle=":",
        label=f"the DP tripod on the body: {tripod[BODY]['return']:.3g}",
    )
    ax.set_title("KafkaPhysics: the paper's experiment learned on the MuJoCo body", fontsize=10)
    ax.legend(fontsize=7, loc="lower right")
    return figure


def gait_text(walk: dict) -> str:
    parts = []
    for where in (MODEL, BODY):
        w = walk[where]
        parts.append(
            f"{walk['name']} on {where} from {walk['start']} ({w['speed']:.2f} clicks/step, "
            f"{w['falls']} falls in {walk['steps']} steps):\n{w['gait']}"
        )
    return "\n\n".join(parts)


def write_walks(walked: Sequence[dict], out: Path) -> list[str]:
    """The tripods' gait diagrams, as text and a picture each (model above, body below)."""
    write_text(out / FILES["gaits"], "\n\n".join(gait_text(w) for w in walked) + "\n")
    for walk, key in zip(walked, ("gait_kafka", "gait_cruse"), strict=True):
        panels = [
            GaitPanel(
                walk[where]["gait"],
                f"{walk['name']} on {where} from {walk['start']}: "
                f"{walk[where]['speed']:.2f} clicks/step over {walk['steps']} steps, "
                f"{walk[where]['falls']} falls",
            )
            for where in (MODEL, BODY)
        ]
        plots.save_png(gait_figure(panels, walk["model"].discretization), out / FILES[key])
    return [FILES["gaits"], FILES["gait_kafka"], FILES["gait_cruse"]]


def write(results: Sequence[dict], figure3_data: dict, effort, seed: int, out: Path) -> dict:
    """Walk the tripods and write the stage's tables and figures from its jobs' ``results``;
    returns what the report and results.json need (plain data)."""
    rows = [row for result in results for row in result.get("rows", [])]
    agreements = {k: v for result in results for k, v in result.get("agreement", {}).items()}
    files = [name for result in results for name in result.get("files", [])]
    walked = walks(figure3_data, effort.body_steps, out)
    files += write_walks(walked, out)
    tripod = walked[0]
    data: dict[str, Any] = {
        "deterministic": not body.draws_random(tripod["model"]),
        "rollouts": rollouts_for(tripod["model"]),
        "body_steps": effort.body_steps,
        "tripods": [{k: v for k, v in w.items() if k != "model"} for w in walked],
        "agreement": dict(sorted(agreements.items())),
        "lines": [],
        "rankings": [],
    }
    if rows:
        lines = summarise(rows, seed)
        text = markdown(lines, tripod)
        note = (
            "Mean over seeds [95% bootstrap interval of the mean]; Kafka (10-step episodes from "
            "BCBCBC, the paper's linear p_explore); every controller scored exactly on the "
            "kinematic model and by a walk on the MuJoCo body, its greedy return over the first "
            f"10 steps and its speed over {effort.body_steps} on both, against the model's DP "
            "optimum (60 clicks, 6 clicks/step).\n\n"
        )
        write_text(out / FILES["table"], note + text)
        write_csv(out / FILES["runs"], *runs_table(rows))
        plots.save_png(scores_figure(lines, tripod), out / FILES["scores"])
        files += [FILES["table"], FILES["runs"], FILES["scores"]]
        learned = [row for row in rows if learned_on(row) == BODY]
        if learned:
            plots.save_png(curves_figure(learned, tripod, seed), out / FILES["curves"])
            files.append(FILES["curves"])
        data.update(lines=lines, rankings=rankings(lines), markdown=text)
    data["files"] = files
    return data
