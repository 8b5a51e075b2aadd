"""A search of the paper's cooperative Q-learning over everything the paper leaves open.

The sensitivity study varies one factor at a time around the paper's setting; this experiment
searches them together with optuna's TPE sampler (seeded from the reproduction's seed, so that
the same seed proposes the same trials): the discount ``gamma``, the initial Q, the linear
``p_explore`` schedule (its start, its end and the fraction of the run it takes to get there),
the fall penalty and whether mirrored legs share a table. Every trial is the paper's Kafka
experiment for every seed, learned in one batch (:func:`agents.batched.learn_seeds`), and scored
as the sensitivity study scores (:mod:`benchmarks.reproduce.scoring`): the mean long-run speed
in clicks per step, which is what the paper's "around 6 clicks/step" measures. The first trial
is the paper's setting, as this reproduction reads it.

Cost: a trial of 30 seeds (3000 steps each, a 1000-step long run) takes about 0.3 s of one
core; TPE's own proposals about 2 ms each. The whole search of 100 trials is one job of about
30 s, which runs beside the reproduction's other jobs on the second core, so it is not split:
TPE learns from every trial before the next, and parallel rounds would have to guess.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from agents.batched import learn_seeds
from agents.schedules import LinearSchedule
from benchmarks.files import write_csv, write_text
from benchmarks.reproduce import scoring
from benchmarks.reproduce.experiment import Claim, Context, Section
from benchmarks.reproduce.jobs import Job
from benchmarks.reproduce.kafka import GAMMA, PAPER_SPEED, STEPS
from benchmarks.reproduce.markdown import table
from benchmarks.reproduce.sensitivity import GOOD, LEARNER, OPTIMISTIC, PAPER, PESSIMISTIC
from benchmarks.sweep import plots
from benchmarks.sweep.aggregate import mean_interval
from benchmarks.sweep.runner import run_seeds
from hexapod_envs import kafka_v0

ID = "search"
TITLE = "A search of the paper's algorithm: every open choice at once"
NEEDS: tuple[str, ...] = ()
OPT_IN = False
FILES = {"table": "search.csv", "markdown": "search.md", "figure": "search.png"}
CONFIDENCE = 0.95
SHOWN = 5
"""The section shows the paper's setting and this many of the fastest trials (the files all)."""


@dataclass(frozen=True)
class Budget:
    """What the search spends."""

    trials: int
    """Trials of the TPE search, the paper's setting first."""
    seeds: int
    """Seeds per trial, learned in one batch (the same seeds in every trial)."""
    steps: int
    """Training steps of every seed (the paper's 3000 but in smoke tests)."""
    long_run_steps: int
    """Steps over which a controller's long-run speed is measured."""
    startup_trials: int
    """Trials TPE draws at random before it models the results."""


BUDGETS = {
    "full": Budget(trials=100, seeds=30, steps=STEPS, long_run_steps=1000, startup_trials=10),
    "quick": Budget(trials=20, seeds=10, steps=STEPS, long_run_steps=300, startup_trials=8),
    "smoke": Budget(trials=4, seeds=2, steps=200, long_run_steps=50, startup_trials=2),
}

SHARING = {"roles": "roles", "legs": None}
"""The ``share`` choices by name: mirrored legs share a table (the paper's), or a table per leg."""
PARAMETERS = ("gamma", "initial_value", "p_start", "p_end", "p_fraction", "fall_penalty", "share")
PARAMETER_NAMES = {
    "gamma": "discount γ",
    "initial_value": "initial Q",
    "p_start": "p_explore at the start",
    "p_end": "p_explore at the end",
    "p_fraction": "fraction of the run to the end value",
    "fall_penalty": "fall penalty (strokes)",
    "share": "tables",
}
PAPER_TRIAL = {
    "gamma": GAMMA,
    "initial_value": PAPER.initial_value,
    "p_start": PAPER.p0,
    "p_end": 0.0,
    "p_fraction": 1.0,
    "fall_penalty": PAPER.fall_penalty,
    "share": "roles",
}
"""The paper's setting as this reproduction reads it (the sensitivity study's), the first trial."""


def space() -> dict[str, Any]:
    """Return the search space: an optuna distribution per parameter (the sensitivity study's levels
    are inside it: γ from 0, initial Q between the bounds of a discounted return at γ 0.9)."""
    from optuna.distributions import CategoricalDistribution, FloatDistribution

    return {
        "gamma": FloatDistribution(0.0, 0.99),
        "initial_value": FloatDistribution(PESSIMISTIC, OPTIMISTIC),
        "p_start": FloatDistribution(0.0, 1.0),
        "p_end": FloatDistribution(0.0, 0.5),
        "p_fraction": FloatDistribution(0.05, 1.0),
        "fall_penalty": FloatDistribution(0.0, 2.0),
        "share": CategoricalDistribution(tuple(SHARING)),
    }


def score_trial(
    params: dict[str, Any], seeds: Sequence[int], steps: int, long_run_steps: int
) -> list[dict[str, float]]:
    """Return the cooperative Q-learning of the paper's experiment (``steps`` training steps) with
    the trial's ``params`` (see :data:`PARAMETERS`), learned for every run seed; each seed's exact
    scores (:func:`benchmarks.reproduce.scoring.score`)."""
    env = kafka_v0.parallel_env(fall_penalty=params["fall_penalty"])
    learners = learn_seeds(
        LEARNER,
        env,
        [run_seeds(s)[0] for s in seeds],
        steps=steps,
        share=SHARING[params["share"]],
        gamma=params["gamma"],
        initial_value=params["initial_value"],
        exploration=LinearSchedule(params["p_start"], params["p_end"], params["p_fraction"]),
    )
    controllers = [learner.greedy_controller() for learner in learners]
    return scoring.score(env.model, controllers, int(env.max_cycles), long_run_steps)


def run_search(seed: int, budget: dict[str, int]) -> dict[str, Any]:
    """Return the TPE search (a :class:`Budget` as a dict), its sampler seeded ``seed``, the
    learners seeded ``seed, seed + 1, ...``.

    Returns:
        ``trials``: per trial, in order, its parameters and every seed's speed, 10-step return
        ratio and fall rate; ``held_out``: the best trial's setting (highest mean speed) learned
        again on as many fresh seeds (the next ones), every seed's speed: its speed without the
        luck of being the best of many trials on the same seeds.
    """
    import optuna

    budget = Budget(**budget)
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    sampler = optuna.samplers.TPESampler(seed=seed, n_startup_trials=budget.startup_trials)
    study = optuna.create_study(direction="maximize", sampler=sampler)
    study.enqueue_trial(PAPER_TRIAL)
    seeds = list(range(seed, seed + budget.seeds))
    distributions = space()
    trials = []
    for _ in range(budget.trials):
        trial = study.ask(distributions)
        params = {name: trial.params[name] for name in PARAMETERS}
        metrics = score_trial(params, seeds, budget.steps, budget.long_run_steps)
        speeds = [m["speed"] for m in metrics]
        study.tell(trial, float(np.mean(speeds)))
        trials.append(
            {
                "params": params,
                "speed": speeds,
                "return_ratio": [m["return_ratio"] for m in metrics],
                "fall_rate": [m["fall_rate"] for m in metrics],
                "optimal_gain": metrics[0]["optimal_gain"],
            }
        )
    best = max(trials, key=lambda trial: np.mean(trial["speed"]))["params"]
    fresh = [s + budget.seeds for s in seeds]
    held_out = score_trial(best, fresh, budget.steps, budget.long_run_steps)
    return {
        "trials": trials,
        "held_out": {"params": best, "seeds": fresh, "speed": [m["speed"] for m in held_out]},
    }


def jobs(context: Context) -> list[Job]:
    """Return one job: TPE proposes each trial from all the trials before it."""
    budget = context.budget
    cost = budget.trials * (0.1 + 0.006 * budget.seeds) * budget.steps / STEPS
    return [
        Job(
            f"TPE search of cooperative Q ({budget.trials} trials x {budget.seeds} seeds)",
            "benchmarks.reproduce.experiments.search:run_search",
            (context.seed, vars(budget)),
            cost,
        )
    ]


def summarise(trials: Sequence[dict[str, Any]], seed: int) -> list[dict[str, Any]]:
    """Return a row per trial, in order: its parameters, the mean speed with its bootstrap interval,
    the fraction of seeds at 0.9 of the tripod's speed, the return ratio and fall rate, and the best
    mean speed up to it."""
    rng = np.random.default_rng(seed)
    rows, best = [], -np.inf
    for number, trial in enumerate(trials):
        speed = np.array(trial["speed"])
        mean, low, high = mean_interval(speed, rng, CONFIDENCE)
        best = max(best, float(mean))
        rows.append(
            {
                "trial": number,
                **trial["params"],
                "seeds": len(speed),
                "speed_mean": float(mean),
                "speed_low": float(low),
                "speed_high": float(high),
                "good_speed_fraction": float(np.mean(speed >= GOOD * PAPER_SPEED - 1e-9)),
                "return_ratio_mean": float(np.mean(trial["return_ratio"])),
                "fall_rate_mean": float(np.mean(trial["fall_rate"])),
                "optimal_gain": trial["optimal_gain"],
                "best_so_far": best,
            }
        )
    return rows


def best_row(rows: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """Return the trial of the highest mean speed (the first of equals)."""
    return max(rows, key=lambda row: row["speed_mean"])


def figure(rows: Sequence[dict[str, Any]], held_out: tuple[float, float, float]):
    """Top: every trial's mean speed (with its interval) in order, the running best, the best
    setting on fresh seeds (``held_out``: mean, low, high), the paper's 6 clicks/step. Bottom:
    speed against each parameter, the best trial marked."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(14.0, 7.0), layout="constrained")
    grid = fig.add_gridspec(2, len(PARAMETERS))
    top = fig.add_subplot(grid[0, :])
    number = np.array([r["trial"] for r in rows])
    mean = np.array([r["speed_mean"] for r in rows])
    low = np.array([r["speed_low"] for r in rows])
    high = np.array([r["speed_high"] for r in rows])
    best = best_row(rows)
    top.errorbar(number, mean, yerr=[mean - low, high - mean], fmt="o", ms=3, alpha=0.6,
                 label=f"trial mean ({100 * CONFIDENCE:g}% interval)")  # fmt: skip
    top.step(number, [r["best_so_far"] for r in rows], where="post", color="tab:green",
             label="best so far")  # fmt: skip
    top.plot([0], [rows[0]["speed_mean"]], "s", color="black", label="the paper's setting")
    top.plot([best["trial"]], [best["speed_mean"]], "*", ms=14, color="tab:orange", label="best")
    fresh, fresh_low, fresh_high = held_out
    top.errorbar([best["trial"] + 0.5], [fresh], yerr=[[fresh - fresh_low], [fresh_high - fresh]],
                 fmt="D", ms=6, color="tab:purple", capsize=3,
                 label="best setting, fresh seeds")  # fmt: skip
    top.axhline(PAPER_SPEED, color="tab:red", linestyle=":", label="paper: about 6")
    top.set_xlabel("trial (TPE, in order)")
    top.set_ylabel("long-run speed (clicks/step)")
    top.legend(fontsize=8, loc="lower right")
    plots.integer_ticks(top)
    axes = []
    for column, name in enumerate(PARAMETERS):
        ax = fig.add_subplot(grid[1, column])
        values = [r[name] for r in rows]
        if name == "share":
            values = [list(SHARING).index(v) for v in values]
            ax.set_xticks(range(len(SHARING)), list(SHARING))
        ax.plot(values, mean, "o", ms=3, alpha=0.5)
        at = list(SHARING).index(best[name]) if name == "share" else best[name]
        ax.plot([at], [best["speed_mean"]], "*", ms=12, color="tab:orange")
        shown = best[name] if name == "share" else f"{best[name]:.3g}"
        ax.set_title(f"{PARAMETER_NAMES[name]}\nbest: {shown}", fontsize=9)
        axes.append(ax)
    axes[0].set_ylabel("long-run speed")
    plots.share_y(axes)
    return plots.titled(
        fig,
        f"Cooperative Q-learning on Kafka: a TPE search over what the paper leaves open "
        f"({len(rows)} trials x {rows[0]['seeds']} seeds)",
    )


def markdown_table(rows: Sequence[dict[str, Any]]) -> str:
    header = ["trial", "γ", "initial Q", "p_explore from", "to", "over", "fall penalty", "tables",
              "long-run speed", "seeds ≥ 5.4 clicks/step", "return / optimum", "falls per step",
              "best so far"]  # fmt: skip
    cells = [
        [
            row["trial"],
            f"{row['gamma']:.3f}",
            f"{row['initial_value']:.1f}",
            f"{row['p_start']:.2f}",
            f"{row['p_end']:.2f}",
            f"{row['p_fraction']:.2f}",
            f"{row['fall_penalty']:.2f}",
            row["share"],
            f"{row['speed_mean']:.2f} [{row['speed_low']:.2f}, {row['speed_high']:.2f}]",
            f"{row['good_speed_fraction']:.2f}",
            f"{row['return_ratio_mean']:.3f}",
            f"{row['fall_rate_mean']:.3f}",
            f"{row['best_so_far']:.2f}",
        ]
        for row in rows
    ]
    return table(header, cells, align="rrrrrrrlrrrrr")


def describe(best: dict[str, Any]) -> str:
    """Return the best trial's setting in words."""
    tables = "mirrored legs sharing a table" if best["share"] == "roles" else "a table per leg"
    return (
        f"γ {best['gamma']:.3f}, Q from {best['initial_value']:.1f}, p_explore from "
        f"{best['p_start']:.2f} to {best['p_end']:.2f} over {best['p_fraction']:.2f} of the run, "
        f"a fall costing {best['fall_penalty']:.2f} strokes, {tables}"
    )


def finish(results: list, context: Context, finished: dict[str, Section]) -> Section:
    """Return the table (CSV and Markdown), the figure and the section, from the search's trials."""
    search = results[0]
    rows = summarise(search["trials"], context.seed)
    out = context.out
    header = list(rows[0])
    write_csv(out / FILES["table"], header, [[row[h] for h in header] for row in rows])
    text = markdown_table(rows)
    write_text(out / FILES["markdown"], text)
    best, paper = best_row(rows), rows[0]
    held_out = np.array(search["held_out"]["speed"])
    rng = np.random.default_rng(context.seed)
    fresh_mean, fresh_low, fresh_high = (float(x) for x in mean_interval(held_out, rng, CONFIDENCE))
    plots.save_png(figure(rows, (fresh_mean, fresh_low, fresh_high)), out / FILES["figure"])
    reaches = best["speed_mean"] >= GOOD * PAPER_SPEED - 1e-9
    good_trials = sum(row["good_speed_fraction"] > 0 for row in rows)
    verdict = (
        f"**It reaches the paper's figure**: {best['speed_mean']:.2f} clicks/step is at least 0.9 "
        "of the tripod's."
        if reaches
        else f"**No trial reproduces it**: none brings the mean long-run speed to "
        f"{GOOD * PAPER_SPEED:g} clicks/step (0.9 of the tripod's); the best lets "
        f"{100 * best['good_speed_fraction']:.0f}% of its seeds walk that fast."
    )
    budget = context.budget
    markdown = (
        f"The sensitivity study above varies one factor at a time; here optuna's TPE sampler "
        f"(seeded {context.seed}) searches them together: γ in [0, 0.99], the initial Q in "
        f"[{PESSIMISTIC:g}, {OPTIMISTIC:g}], p_explore falling linearly from a start in [0, 1] "
        "to an end in [0, 0.5] over a fraction in [0.05, 1] of the run, the fall penalty in "
        f"[0, 2] strokes, and a table per leg role or per leg. {budget.trials} trials (the first "
        f"is the paper's setting, {budget.startup_trials} drawn at random before TPE models the "
        f"rest), each the Figure 5 experiment ({budget.steps} steps) for {budget.seeds} seeds "
        "learned in one batch and scored as the sensitivity study scores: the mean long-run "
        f"speed over {budget.long_run_steps} steps. (`{FILES['table']}` and "
        f"`{FILES['markdown']}` have every trial.)\n\n"
        f"The best trial (trial {best['trial']}) walks {best['speed_mean']:.2f} "
        f"[{best['speed_low']:.2f}, {best['speed_high']:.2f}] clicks/step with "
        f"{describe(best)}; learned again on {held_out.size} fresh seeds (the best of many "
        f"trials on the same seeds is partly luck) it walks {fresh_mean:.2f} "
        f"[{fresh_low:.2f}, {fresh_high:.2f}]. The paper's setting walks {paper['speed_mean']:.2f} "
        f"[{paper['speed_low']:.2f}, {paper['speed_high']:.2f}]. {good_trials} of "
        f"{len(rows)} trials let at least one seed walk at 0.9 of the tripod's speed. "
        f"{verdict}\n\nThe paper's setting and the {SHOWN} fastest other trials:\n\n"
        + markdown_table([paper, *sorted(rows[1:], key=lambda r: -r["speed_mean"])[:SHOWN]])
        + f"\n![TPE search of cooperative Q-learning]({FILES['figure']})\n"
    )
    claim = Claim(
        "learned speed, the best of a TPE search over what the paper leaves open",
        f"around {PAPER_SPEED:g} clicks/step",
        f"{best['speed_mean']:.2f} clicks/step (trial {best['trial']} of {len(rows)}; "
        f"{fresh_mean:.2f} on fresh seeds)",
    )
    return Section(
        ID,
        TITLE,
        markdown,
        {
            "trials": len(rows),
            "seeds": best["seeds"],
            "best": best,
            "paper_setting": paper,
            "best_held_out": {
                "seeds": int(held_out.size),
                "speed_mean": fresh_mean,
                "speed_low": fresh_low,
                "speed_high": fresh_high,
            },
            "reaches_paper_speed": bool(reaches),
        },
        list(FILES.values()),
        [claim],
    )
