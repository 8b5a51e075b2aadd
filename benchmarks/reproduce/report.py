"""report.md and results.json: each of our figures and numbers beside the paper's.

The paper's claims are quoted; ours are measured, and where they differ the report says so and
by how much. results.json holds the headline numbers (no timings: a given seed gives the same file).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

from benchmarks.reproduce import baselines, figure3, figure5, figure6
from benchmarks.reproduce.baselines import OPTIMUM, RANDOM, Row
from benchmarks.reproduce.budgets import PAPER_REACH, PAPER_SPEED, WINDOW, Budget
from benchmarks.reproduce.figure3 import Figure3
from benchmarks.reproduce.files import write_json, write_text
from benchmarks.reproduce.kafka_run import LEARNER, KafkaRun
from benchmarks.reproduce.markdown import block, percent, table

FORMAT = "hexapod-gaits/reproduction"
FORMAT_VERSION = 1
FILES = {"report": "report.md", "results": "results.json"}
TITLE = "A step in the right direction: learning hexapod gaits through reinforcement"

QUOTES = {
    "reach": "The best solution we found in this way was labelled φ_tripod which got to a tripod "
    "gait from 98.4% of all possible initial conditions.",
    "portrait": "Beginning from any node on the attractor basin portrait, and following the "
    "transitions inward (one per time-step), one will always wind up on the inner hexagon "
    "(tripod gait).",
    "speed": "The middle figure approximately represents the instantaneous speed of the robot "
    "which we can see improves significantly over time to a level comparable but slightly below "
    "that of a tripod gait (around 6 click/time-step).",
    "regular": "We can see the pattern becoming more regular at later times. By the end of the "
    "experiment, Kafka had learned a gait which was similar in performance and nature to the "
    "tripod.",
}


def config(budget: Budget, seed: int, seeds: int) -> dict[str, Any]:
    """What the run was asked to do (everything results depend on)."""
    return {
        "budget": budget.name,
        "seed": seed,
        "seeds": seeds,
        "slow_seeds": min(seeds, budget.slow_seeds),
        "slow_steps": budget.slow_steps,
        "generation_cap": budget.generations,
        "eval_steps": budget.eval_steps,
    }


def results(
    settings: dict, fig3: Figure3, run: KafkaRun, rows: Sequence[Row], files: Sequence[str]
) -> dict[str, Any]:
    """The headline numbers of every section (results.json)."""
    return {
        "format": FORMAT,
        "version": FORMAT_VERSION,
        "config": settings,
        "figure3": figure3.headline(fig3),
        "figure5": figure5.headline(run),
        "figure6": figure6.headline(run),
        "baselines": baselines.headline(rows),
        "files": sorted([*files, *FILES.values()]),
    }


def command(settings: dict) -> str:
    flag = {"full": "", "quick": " --quick", "smoke": " --smoke"}[settings["budget"]]
    return f"hexapod reproduce{flag} --seed {settings['seed']} --n-seeds {settings['seeds']}"


def section_figure3(data: dict, fig3: Figure3) -> str:
    states = data["joint_states"]
    ours = (
        f"φ_tripod (our GA's best, {data['generations']} generations, seed "
        f"{fig3.ga.options.seed}) reaches the tripod from **{data['reach_states']}/{states} = "
        f"{percent(data['reach_fraction'])}** of all joint states."
    )
    if data["reached_bound"]:
        verdict = (
            f"This is the paper's figure: {data['symmetry_bound_states']}/{states} = "
            f"{percent(data['symmetry_bound'])} rounds to its 98.4%, and it is the most any "
            "controller can reach when mirrored legs share one table. The "
            f"{states - data['symmetry_bound_states']} mirror-symmetric joint states (every left "
            "leg in its partner's zone) stay symmetric under such a controller, and the tripod is "
            "not symmetric, so they never reach it: the paper's 98.4% is this symmetry bound."
        )
    else:
        verdict = (
            f"**Below the paper's 98.4%**: the GA stopped at this budget's cap of "
            f"{data['generations']} generations before reaching the symmetry bound "
            f"{data['symmetry_bound_states']}/{states} = {percent(data['symmetry_bound'])} (the "
            "paper's 98.4%); a full run (no --quick / --smoke) goes on until it does."
        )
    gait = block(f"{fig3.gait}\n{fig3.cycle}")
    beside = table(
        ["Paper", "This reproduction"],
        [
            [f'"{QUOTES["reach"]}"', ours],
            [
                "Figure 3 (left): the time history (gait diagram) of φ_tripod from one initial "
                "condition.",
                "![gait diagram](figure3_gait.png)",
            ],
            [
                "Figure 3 (right): its attractor basin portrait; the inner hexagon is the ABDDCC "
                "tripod.",
                "![basin portrait](figure3_portrait.png)",
            ],
            ["(the GA of Earon et al. [6])", "![fitness per generation](figure3_fitness.png)"],
        ],
    )
    return f"""## Figure 3: φ_tripod, the GA's tripod controller (Cruse: 4 zones, sparse coupling)

{beside}
{verdict}

Our gait diagram, from the random initial condition {data["initial_condition"]} (a column per
step, the leftmost the initial condition; `X` marks a step into a fall):

{gait}
The paper says "{QUOTES["portrait"]}" That holds for the nodes its portrait draws, the tripod's
basin. Over all joint states our φ_tripod has these attractors:

{block(fig3.attractors)}"""


def why_cooperative_differs(rows: Sequence[Row]) -> str:
    coop = next((r for r in rows if r.learner == LEARNER), None)
    better = [
        r.learner
        for r in rows
        if coop is not None
        and r.learner not in (OPTIMUM, RANDOM, LEARNER)
        and r.summary["return_ratio"][0] > coop.summary["return_ratio"][0]
    ]
    text = (
        'Why ours may differ: the paper reports one "typical run" on the real robot and leaves '
        "γ and the initial Q open; here the treadmill is the kinematic model, whose optimum is "
        "exactly the tripod's 6 clicks/step. A likely reason on our side: cooperative Q-learning "
        "keeps the best reward seen (r_max, optimistic in the reward) but overwrites Q with the "
        "value of the last next state seen, which during the run is mostly reached through the "
        "other legs' exploratory actions."
    )
    if better:
        text += (
            f" On the same experiment {', '.join(better)} get a higher greedy return (baselines "
            "below)."
        )
    return text


def section_figure5(data: dict, rows: Sequence[Row]) -> str:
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
            ["the greedy controller after learning (long rollout)", "", f"{greedy:.3g}"],
            ["the tripod gait", f"{PAPER_SPEED:g}", f"{tripod:g}"],
            ["the DP optimum (the model's physical limit)", "", f"{data['optimal_gain']:g}"],
        ],
    )
    return f"""## Figure 5: cooperative Q-learning on Kafka (3 zones, full coupling)

{data["episodes"]} episodes of 10 steps from BCBCBC ({data["steps"]} time steps, seed
{data["seed"]}), one table per leg role (Q_f, Q_c, Q_r, mirrored legs sharing), γ = 0.9, the
paper's linear p_explore from 1 to 0 over the run. The odometer counts distance over the whole
run (it does not reset between episodes); the slope is the analytic derivative of a cubic fitted
to it, as in the paper.

{beside}
{speeds}
{verdict}

The greedy controller's {data["greedy_cycle"]}.
"""


def section_figure6(windows: Sequence[figure6.Window], data: dict) -> str:
    first, last = windows[0], windows[-1]
    regular = last.distinct < first.distinct or last.falls < first.falls
    trend = (
        f"The pattern does become more regular: from {first.distinct} different gaits in "
        f"{first.episodes} episodes and {first.falls} falls in the first window to "
        f"{last.distinct} and {last.falls} in the last, as p_explore falls to 0."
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
                f"{w.start}-{w.start + WINDOW - 1}",
                f"{w.p_explore[0]:.2f} to {w.p_explore[1]:.2f}",
                f"{w.speed:.2f}",
                w.falls,
                f"{w.distinct} / {w.episodes}",
            ]
            for w in windows
        ],
        align="llrrr",
    )
    texts = "\n".join(f"{w.title}\n\n{block(w.text)}" for w in windows)
    return f"""## Figure 6: gait diagrams at four times of the run

{beside}
{measured}
{trend} {nature}

Each window starts an episode (BCBCBC) every 10 columns; `X` in the `fall` row marks a column the
robot fell into.

{texts}"""


def _ranked(row: Row) -> str:
    paper = " (the paper's)" if row.learner == LEARNER else ""
    return f"{row.learner}{paper} {row.summary['return_ratio'][0]:.3g}"


def section_baselines(rows: Sequence[Row], settings: dict) -> str:
    learned = sorted(
        (r for r in rows if r.learner not in (OPTIMUM, RANDOM)),
        key=lambda r: -r.summary["return_ratio"][0],
    )
    ranking = ", ".join(_ranked(r) for r in learned)
    random = next(r for r in rows if r.learner == RANDOM)
    slow = [r for r in learned if baselines.is_slow(r.learner)]
    slow_note = ""
    if slow:
        slow_note = (
            " The DQN baselines cost far more per run than the tabular learners (tens of "
            f"seconds against one), so they get {settings['slow_seeds']} seed(s) and "
            f"{settings['slow_steps']} training steps; they run with one robot (n_envs=1), the "
            "paper's linear p_explore from 1 to 0, and SB3's first 500 transitions of random "
            "actions; their other hyperparameters are the defaults of agents.dqn."
        )
    return f"""## Baselines: the same experiment for every per-step learner

Every learner that learns per step gets the Figure 5 experiment (Kafka, 10-step episodes from
BCBCBC, the paper's linear p_explore, 3000 steps), over {settings["seeds"]} seeds from
{settings["seed"]}. Scored: the greedy controller's 10-step return from BCBCBC as a fraction of the
DP optimum (60 clicks), and its speed over a {settings["eval_steps"]}-step rollout. The paper has
no such table; it ran one learner once.{slow_note}

{baselines.markdown(rows)}
By mean return ratio: {ranking}. Random lookup tables (one per seed) fall on
{percent(random.summary["fall_rate"][0])} of their steps.
"""


def markdown(settings: dict, data: dict, fig3: Figure3, run: KafkaRun, rows: Sequence[Row]) -> str:
    coop = next((r for r in rows if r.learner == LEARNER), None)
    f3, f5 = data["figure3"], data["figure5"]
    windows = figure6.windows(run)
    tripod = (
        "is the tripod"
        if f5["greedy_is_tripod"]
        else f"is a period-{f5['greedy_period']} cycle, not the tripod"
    )
    claims = [
        [
            "φ_tripod reaches the tripod from",
            f"{percent(PAPER_REACH)} of the initial conditions",
            f"{percent(f3['reach_fraction'])} ({f3['reach_states']}/{f3['joint_states']}; "
            f"symmetry bound {percent(f3['symmetry_bound'])})",
        ],
        [
            "cooperative Q-learning's speed after 3000 steps",
            f"around {PAPER_SPEED:g} clicks/step",
            f"{f5['final_slope']:.3g} (cubic slope), {f5['greedy_speed']:.3g} (greedy "
            f"controller); tripod {f5['tripod_speed']:g}",
        ],
        [
            "the gait at the end of the run",
            "more regular, similar to the tripod",
            f"{windows[-1].distinct} different gaits in the last {windows[-1].episodes} episodes "
            f"(first window: {windows[0].distinct}); the greedy gait {tripod}",
        ],
    ]
    if coop is not None:
        mean, low, high = coop.summary["return_ratio"]
        claims.append(
            [
                f"cooperative Q-learning over {coop.seeds} seeds (greedy return / optimum)",
                "one typical run",
                f"{mean:.3g} [{low:.3g}, {high:.3g}]",
            ]
        )
    summary = table(["claim", "paper", "this reproduction"], claims)
    files = "\n".join(f"- `{name}`" for name in data["files"])
    return f"""# Reproduction: "{TITLE}"

Barfoot, Earon & D'Eleuterio. Regenerated by `{command(settings)}` (budget
`{settings["budget"]}`); every number below is simulated on the kinematic treadmill model of
DESIGN 3 (not on the robot), and the same seed gives the same files.

{summary}
{section_figure3(f3, fig3)}
{section_figure5(f5, rows)}
{section_figure6(windows, f5)}
{section_baselines(rows, settings)}
## Files

{files}
"""


def write(
    out: Path,
    settings: dict,
    fig3: Figure3,
    run: KafkaRun,
    rows: Sequence[Row],
    files: Sequence[str],
) -> dict[str, Any]:
    """Write report.md and results.json; returns the results."""
    data = results(settings, fig3, run, rows, files)
    write_json(out / FILES["results"], data)
    write_text(out / FILES["report"], markdown(settings, data, fig3, run, rows))
    return data
