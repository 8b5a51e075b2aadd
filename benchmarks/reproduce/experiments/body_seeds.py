"""The paper's Kafka experiment learned on the MuJoCo body, every tabular learner at the physics
experiment's seeds (20 in the full run), in a table of its own.

Learns nothing: the runs are the physics experiment's (:mod:`benchmarks.reproduce.experiments.
physics`, its ``seeds``): every tabular learner (:data:`agents.registry.TABULAR_LEARNERS`) learns
the paper's experiment (``share="roles"``, linear ``p_explore``, 3000 steps of 10-step episodes
from BCBCBC) on ``KafkaPhysics``, the baselines' first seeds, each learner's seeds in one batch.
Each greedy controller is scored on the body (:mod:`benchmarks.reproduce.body`) and exactly on the
kinematic model (:mod:`benchmarks.reproduce.scoring`), against the model's DP optimum; the DP
tripod's own policy walked on the body is the reference (what a perfect learner's controller
scores there). This section adds to the physics experiment's figures (whose means and bootstrap
intervals it shows) the share of seeds at the optimum on the model; the
claim row is the physics experiment's.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

import numpy as np

from agents.registry import TABULAR_LEARNERS
from benchmarks.files import write_csv, write_text
from benchmarks.reproduce.experiment import Context, Section
from benchmarks.reproduce.experiments import physics as physics_experiment
from benchmarks.reproduce.experiments.seeds_at_optimum import TOLERANCE, wilson
from benchmarks.reproduce.jobs import Job
from benchmarks.reproduce.markdown import table
from benchmarks.reproduce.physics import BODY, MODEL
from benchmarks.sweep import plots

ID = "body_seeds"
TITLE = "The Kafka experiment learned on the body, every tabular learner at full seeds"
NEEDS = ("physics",)
OPT_IN = False


@dataclasses.dataclass(frozen=True)
class Budget:
    """Nothing of its own: the runs are the physics experiment's (its budget's ``seeds``)."""


BUDGETS = {"full": Budget(), "quick": Budget(), "smoke": Budget()}
FILES = {"table": "body_seeds.md", "csv": "body_seeds.csv", "figure": "body_seeds.png"}
COLUMNS = ("learner", "seeds", "body_ratio", "body_low", "body_high", "body_speed", "model_ratio",
           "at_optimum", "share_low", "share_high")  # fmt: skip
"""The CSV's columns, keys of a learner's row (no timing: every file of a seed is the same in
every run)."""


def jobs(context: Context) -> list[Job]:
    """None: the physics experiment learns the runs."""
    return []


def summary(line: dict[str, Any], runs: list[dict]) -> dict[str, Any]:
    """Return one learner's row from the physics experiment's ``line`` of it learned on the body
    (its means and bootstrap intervals) and its ``runs`` there (sweep rows: the share at the optimum
    on the model, with its Wilson interval)."""
    on_body, on_model = line[BODY], line[MODEL]
    model_ratio = np.array([run["model_metrics"]["return_ratio"] for run in runs])
    at = int((model_ratio >= 1 - TOLERANCE).sum())
    share_low, share_high = wilson(at, model_ratio.size)
    return {
        "learner": line["learner"],
        "seeds": int(model_ratio.size),
        "body_ratio": on_body["return_ratio"]["mean"],
        "body_low": on_body["return_ratio"]["low"],
        "body_high": on_body["return_ratio"]["high"],
        "body_speed": on_body["speed"]["mean"],
        "model_ratio": on_model["return_ratio"]["mean"],
        "at_optimum": at,
        "share": at / model_ratio.size,
        "share_low": share_low,
        "share_high": share_high,
    }


def rows_of(physics: Section) -> list[dict[str, Any]]:
    """Return a row per tabular learner the physics experiment learned on the body (none if it
    learned nothing there), in :data:`TABULAR_LEARNERS` order."""
    on_body = {ln["learner"]: ln for ln in physics.results["lines"] if ln["learned_on"] == BODY}
    runs = physics.data["body_runs"]
    return [
        summary(on_body[name], [run for run in runs if run["spec"]["algo"] == name])
        for name in TABULAR_LEARNERS
        if name in on_body
    ]


def finish(results: list, context: Context, finished: dict[str, Section]) -> Section:
    """Return the table (Markdown and CSV), the figure and the section, from the physics
    experiment's runs on the body."""
    physics = finished["physics"]
    walked = physics.results["tripods"][0][BODY]  # the DP tripod's policy from BCBCBC
    tripod = {"body_ratio": walked["return_ratio"], "body_speed": walked["speed"]}
    rows = rows_of(physics)
    if not rows:
        text = (
            "This effort learns nothing on the body; the full run does (the physics "
            f"experiment's runs, {physics_experiment.BUDGETS['full'].seeds} seeds per tabular "
            "learner).\n"
        )
        return Section(ID, TITLE, text, {"rows": [], "tripod": tripod})
    out = Path(context.out)
    header = ["learner", "seeds", "return ratio on the body [95% interval]",
              "speed on the body", "return ratio on the model",
              "optimal on the model [95% interval]"]  # fmt: skip
    lines = [
        [plots.learner_name(r["learner"]), r["seeds"],
         f"{r['body_ratio']:.3f} [{r['body_low']:.3f}, {r['body_high']:.3f}]",
         f"{r['body_speed']:.2f}", f"{r['model_ratio']:.3f}",
         f"{r['at_optimum']}/{r['seeds']} [{r['share_low']:.3f}, {r['share_high']:.3f}]"]
        for r in rows
    ]  # fmt: skip
    lines.append(
        ["the DP tripod's policy", "-", f"{tripod['body_ratio']:.3f}",
         f"{tripod['body_speed']:.2f}", "1.000", "-"]
    )  # fmt: skip
    markdown_table = table(header, lines, "lrrrrr")
    write_text(out / FILES["table"], markdown_table)
    write_csv(out / FILES["csv"], list(COLUMNS), [[r[k] for k in COLUMNS] for r in rows])
    plots.save_png(figure(rows, tripod["body_ratio"]), out / FILES["figure"])
    n = rows[0]["seeds"]
    text = (
        f"{markdown_table}\n![return ratio on the body]({FILES['figure']})\n\n"
        f"The physics experiment's runs on the body: {n} seeds per learner (the baselines' "
        f"first), each learner's learned in one batch; means and 95% bootstrap intervals as in "
        f"its table, the share of seeds whose greedy return on the model is the optimum's, "
        "with its Wilson interval.\n"
    )
    results_out = {"rows": rows, "tripod": tripod}
    return Section(ID, TITLE, text, results_out, list(FILES.values()))


def figure(rows: list[dict[str, Any]], tripod: float):
    """Plot each learner's mean return ratio on the body with its interval, and the DP tripod's."""
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4))
    y = np.arange(len(rows))
    mean = np.array([r["body_ratio"] for r in rows])
    error = np.array(
        [[r["body_ratio"] - r["body_low"], r["body_high"] - r["body_ratio"]] for r in rows]
    )
    ax.barh(y, mean, xerr=error.T, color="tab:green", capsize=3)
    ax.axvline(tripod, color="k", linestyle="--", label="the DP tripod's policy")
    ax.set_yticks(y, [plots.learner_name(r["learner"]) for r in rows])
    ax.invert_yaxis()
    ax.set_xlabel("greedy return / optimum, on the body")
    ax.set_title(f"Kafka learned on the body, {rows[0]['seeds']} seeds per learner")
    ax.legend(loc="lower right", fontsize=8)
    fig.tight_layout()
    return fig
