"""Figures 5 and 6: the paper's cooperative Q-learning run on Kafka, and how its gait settles.

Measures one run of the paper's section 5 (:mod:`benchmarks.reproduce.kafka_run`, the baselines'
first ``cooperative_q`` seed): the odometer, its cubic's slope and ``p_explore`` over the 3000
steps (:mod:`benchmarks.reproduce.figure5`), the greedy controller's speed and return against the
tripod's, and the gait diagrams of four 100-step windows (:mod:`benchmarks.reproduce.figure6`).
Writes ``figure5*`` and ``figure6*``; results: Figure 5's numbers, with the windows under
``figure6``. Its section reads the baselines' cooperative Q-learning over seeds.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from benchmarks.reproduce.baselines import OPTIMUM, RANDOM, Row
from benchmarks.reproduce.experiment import Claim, Context, Section, without
from benchmarks.reproduce.figure6 import WINDOW
from benchmarks.reproduce.jobs import Job
from benchmarks.reproduce.kafka import PAPER_SPEED
from benchmarks.reproduce.kafka_run import LEARNER
from benchmarks.reproduce.markdown import block, percent, table
from benchmarks.sweep.plots import learner_name

ID = "figure5"
TITLE = "Figure 5: cooperative Q-learning on Kafka (3 zones, full coupling)"
NEEDS = ("baselines",)
OPT_IN = False
TEXTS = ("title", "text")
"""The windows' texts for the report (not numbers for results.json)."""
QUOTES = {
    "speed": "The middle figure approximately represents the instantaneous speed of the robot "
    "which we can see improves significantly over time to a level comparable but slightly below "
    "that of a tripod gait (around 6 click/time-step).",
    "regular": "We can see the pattern becoming more regular at later times. By the end of the "
    "experiment, Kafka had learned a gait which was similar in performance and nature to the "
    "tripod.",
}
FIGURE6_TITLE = "Figure 6: gait diagrams at four times of the run"


@dataclass(frozen=True)
class Budget:
    """What the run spends besides the paper's fixed 3000 steps."""

    long_run_steps: int
    """Steps over which the greedy controller's long-run speed is measured."""


BUDGETS = {
    "full": Budget(long_run_steps=1000),
    "quick": Budget(long_run_steps=300),
    "smoke": Budget(long_run_steps=50),
}


def jobs(context: Context) -> list[Job]:
    """Return one job: the run, both figures."""
    arguments = (context.seed, context.budget.long_run_steps, str(context.out))
    label = "cooperative Q-learning on Kafka"
    return [Job(label, "benchmarks.reproduce.figure5:job", arguments, 2.3)]


def finish(results: list, context: Context, finished: dict[str, Section]) -> Section:
    """Figure 5's section, then Figure 6's; the claims of the speed and of the gait."""
    (found,) = results
    fig5, windows = found["figure5"], found["figure6"]
    rows = finished["baselines"].data["rows"]
    tripod = (
        "is the tripod"
        if fig5["greedy_is_tripod"]
        else f"is a period-{fig5['greedy_period']} cycle, not the tripod"
    )
    claims = [
        Claim(
            "cooperative Q-learning's speed after 3000 steps",
            f"around {PAPER_SPEED:g} clicks/step",
            f"{fig5['final_slope']:.3g} (cubic slope), {fig5['greedy_speed']:.3g} (greedy "
            f"controller); tripod {fig5['tripod_speed']:g}",
        ),
        Claim(
            "the gait at the end of the run",
            "more regular, similar to the tripod",
            f"{windows[-1]['distinct_gaits']} different gaits in the last "
            f"{windows[-1]['episodes']} episodes (first window: {windows[0]['distinct_gaits']}); "
            f"the greedy gait {tripod}",
        ),
    ]
    text = (
        f"{figure5_markdown(fig5, rows)}\n## {FIGURE6_TITLE}\n\n{figure6_markdown(windows, fig5)}"
    )
    return Section(
        ID,
        TITLE,
        text,
        {**fig5, "figure6": without(windows, TEXTS)},
        found["files"],
        claims,
    )


def why_cooperative_differs(rows: Sequence[Row]) -> str:
    """Why our cooperative Q-learning may walk slower than the paper's, and who does better."""
    coop = next((r for r in rows if r.learner == LEARNER), None)
    better = [
        learner_name(r.learner)
        for r in rows
        if coop is not None
        and r.learner not in (OPTIMUM, RANDOM, LEARNER)
        and r.summary["return_ratio"][0] > coop.summary["return_ratio"][0]
    ]
    text = (
        'Why ours may differ: the paper reports one "typical run" on the real robot and leaves '
        "γ and the initial Q open (the sensitivity study below varies them); here the treadmill "
        "is the kinematic model, whose optimum is exactly the tripod's 6 clicks/step. A likely "
        "reason on our side: cooperative Q-learning keeps the best reward seen (r_max, "
        "optimistic in the reward) but overwrites Q with the value of the last next state seen, "
        "which during the run is mostly reached through the other legs' exploratory actions."
    )
    if better:
        text += (
            f" On the same experiment {', '.join(better)} get a higher greedy return (baselines "
            "below)."
        )
    return text


def figure5_markdown(data: dict, rows: Sequence[Row]) -> str:
    """Return the body of Figure 5's section: the run's speeds beside the paper's, and the
    baselines'."""
    coop = next((r for r in rows if r.learner == LEARNER), None)
    tripod, greedy = data["tripod_speed"], data["greedy_speed"]
    close = greedy >= 0.9 * tripod
    if close:
        verdict = (
            f"As in the paper, the learned gait walks at about the tripod's speed ({greedy:.3g} "
            f"of {tripod:g} clicks/step)."
        )
    else:
        verdict = (
            f"**This differs from the paper.** Our run learns to walk (the odometer's slope rises "
            f"from the random walk of the first episodes to {data['final_slope']:.3g} clicks/step "
            f"at the end, and the greedy controller walks at {greedy:.3g}) but stays far below "
            f"the tripod's {tripod:g} clicks/step, at {percent(greedy / tripod)} of it; its greedy "
            f"10-step return from BCBCBC is {data['greedy_return']:.3g} of the optimal "
            f"{data['optimal_return']:g} clicks ({data['return_ratio']:.3g})."
        )
    if coop is not None and coop.seeds > 1:
        mean, low, high = coop.summary["return_ratio"]
        ours = data["return_ratio"]
        where = "inside" if low <= ours <= high else ("above" if ours > high else "below")
        verdict += (
            f" Over {coop.seeds} seeds (the baselines below) cooperative Q-learning's greedy "
            f"return is {mean:.3g} [{low:.3g}, {high:.3g}] of the optimum and {coop.optimal} of "
            f"{coop.seeds} seeds reach the optimum; this run's {ours:.3g} lies {where} that "
            "interval."
        )
    if not close:
        verdict += f"\n\n{why_cooperative_differs(rows)}"
    beside = table(
        ["Paper", "This reproduction"],
        [[f'"{QUOTES["speed"]}"', "![odometer, slope, p_explore](figure5.png)"]],
    )
    speeds = table(
        ["speed (clicks / time step)", "paper", "ours"],
        [
            [
                "slope of the cubic at the last step",
                f"around {PAPER_SPEED:g}, slightly below the tripod",
                f"{data['final_slope']:.3g}",
            ],
            ["measured over the last 300 steps", "", f"{data['late_speed']:.3g}"],
            ["the greedy controller after learning (long run)", "", f"{greedy:.3g}"],
            ["the tripod gait", f"{PAPER_SPEED:g}", f"{tripod:g}"],
            ["the DP optimum (the model's physical limit)", "", f"{data['optimal_gain']:g}"],
        ],
    )
    return f"""{data["episodes"]} episodes of 10 steps from BCBCBC ({data["steps"]} time steps, seed
{data["seed"]}), one table per leg role (Q_f, Q_c, Q_r, mirrored legs sharing), γ = 0.9, the
paper's linear p_explore from 1 to 0 over the run. The odometer counts distance over the whole
run (it does not reset between episodes); the slope is the analytic derivative of a cubic fitted
to it, as in the paper.

{beside}
{speeds}
{verdict}

The greedy controller's {data["greedy_cycle"]}.
"""


def figure6_markdown(windows: Sequence[dict], data: dict) -> str:
    """Return the body of Figure 6's section: the four windows measured, and their gait diagrams."""
    first, last = windows[0], windows[-1]
    regular = last["distinct_gaits"] < first["distinct_gaits"] or last["falls"] < first["falls"]
    trend = (
        f"The pattern does become more regular: from {first['distinct_gaits']} different gaits "
        f"in {first['episodes']} episodes and {first['falls']} falls in the first window to "
        f"{last['distinct_gaits']} and {last['falls']} in the last, as p_explore falls to 0."
        if regular
        else "We do not see the pattern become more regular between the first and last window."
    )
    nature = (
        "As in the paper, the gait it settles into (its greedy controller's) is the tripod."
        if data["greedy_is_tripod"]
        else "**Unlike the paper**, the gait it settles into (its greedy controller's limit "
        f"cycle, above) is a period-{data['greedy_period']} cycle at "
        f"{data['greedy_speed']:.3g} clicks/step, not the tripod; the optimal gait from BCBCBC "
        "is the tripod BCBCBC -> CACACA -> CBCBCB -> ACACAC at 6 clicks/step."
    )
    beside = table(
        ["Paper", "This reproduction"],
        [[f'"{QUOTES["regular"]}"', "![gait diagrams of four windows](figure6.png)"]],
    )
    measured = table(
        ["steps", "p_explore", "clicks/step", "falls", "different gaits / episodes"],
        [
            [
                f"{w['start']}-{w['start'] + WINDOW - 1}",
                f"{w['p_explore'][0]:.2f} to {w['p_explore'][1]:.2f}",
                f"{w['speed']:.2f}",
                w["falls"],
                f"{w['distinct_gaits']} / {w['episodes']}",
            ]
            for w in windows
        ],
        align="llrrr",
    )
    texts = "\n".join(f"{w['title']}\n\n{block(w['text'])}" for w in windows)
    return f"""{beside}
{measured}
{trend} {nature}

Each window starts an episode (BCBCBC) every 10 columns; `X` in the `fall` row marks a column the
robot fell into.

{texts}"""
