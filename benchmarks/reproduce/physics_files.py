"""The physics experiment's files: the tripods' gait diagrams (text and pictures), the comparison
table, every run, the scores and the learning curves on the body."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from benchmarks.files import write_csv, write_text
from benchmarks.reproduce import body
from benchmarks.reproduce.gait_png import GaitPanel, gait_figure
from benchmarks.reproduce.physics import BODY, FILES, MODEL, PLACES, rollouts_for
from benchmarks.reproduce.physics_summary import (
    learned_on,
    markdown,
    rankings,
    runs_table,
    summarise,
)
from benchmarks.sweep import plots
from benchmarks.sweep.aggregate import runs_of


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
                label=f"learned on {PLACES[where]}, on {PLACES[scored]}",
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
    return plots.titled(
        figure,
        "Kafka: the tabular learners on the kinematic model and on the MuJoCo body",
    )


def curves_figure(rows: Sequence[dict], tripod: dict, seed: int):
    """Plot the learning curves on the body (:func:`plots.learning_curves`), with the DP tripod's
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
            f"{walk['name']} on {PLACES[where]} from {walk['start']} "
            f"({w['speed']:.2f} clicks/step, "
            f"{w['falls']} falls in {walk['steps']} steps):\n{w['gait']}"
        )
    return "\n\n".join(parts)


def write_walks(walked: Sequence[dict], out: Path) -> list[str]:
    """Return the tripods' gait diagrams, as text and a picture each (model above, body below)."""
    write_text(out / FILES["gaits"], "\n\n".join(gait_text(w) for w in walked) + "\n")
    for walk, key in zip(walked, ("gait_kafka", "gait_cruse"), strict=True):
        panels = [
            GaitPanel(
                walk[where]["gait"],
                f"{walk['name']} on {PLACES[where]} from {walk['start']}: "
                f"{walk[where]['speed']:.2f} clicks/step over {walk['steps']} steps, "
                f"{walk[where]['falls']} falls",
            )
            for where in (MODEL, BODY)
        ]
        plots.save_png(gait_figure(panels, walk["robot"].discretization), out / FILES[key])
    return [FILES["gaits"], FILES["gait_kafka"], FILES["gait_cruse"]]


def write(
    results: Sequence[dict], walked: Sequence[dict], body_steps: int, seed: int, out: Path
) -> dict[str, Any]:
    """Write the experiment's tables and figures from its jobs' ``results`` and the tripods'
    walks (:func:`benchmarks.reproduce.physics_walks.walks`, of ``body_steps``); returns what
    the report and results.json need (plain data)."""
    rows = [row for result in results for row in result.get("rows", [])]
    agreements = {k: v for result in results for k, v in result.get("agreement", {}).items()}
    files = [name for result in results for name in result.get("files", [])]
    files += write_walks(walked, out)
    tripod = walked[0]
    data: dict[str, Any] = {
        "deterministic": not body.draws_random(tripod["robot"]),
        "rollouts": rollouts_for(tripod["robot"]),
        "body_steps": body_steps,
        "tripods": [{k: v for k, v in w.items() if k != "robot"} for w in walked],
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
            f"10 steps and its speed over {body_steps} on both, against the model's DP "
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
