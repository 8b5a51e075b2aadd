"""report.md and results.json: each of our figures and numbers beside the paper's, then what
goes past it.

The paper's claims are quoted; ours are measured, and where they differ the report says so and
by how much. results.json holds the headline numbers (no timings: a given seed gives the same
file). The model is the README's kinematic treadmill; the report cites the README for it.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

from benchmarks.files import write_json, write_text
from benchmarks.reproduce import baselines, physics_report, sensitivity
from benchmarks.reproduce.baselines import OPTIMUM, RANDOM, Row
from benchmarks.reproduce.effort import PAPER_REACH, PAPER_SPEED, WINDOW, Effort
from benchmarks.reproduce.kafka_run import LEARNER
from benchmarks.reproduce.markdown import block, percent, table
from benchmarks.sweep.plots import learner_name

FORMAT = "hexapod-gaits/reproduction"
FORMAT_VERSION = 3
FILES = {"report": "report.md", "results": "results.json"}
TITLE = "A step in the right direction: learning hexapod gaits through reinforcement"
TEXTS = ("gait", "cycle", "attractors", "title", "text", "markdown")
"""Keys of the stages' results that hold text for the report, not numbers for results.json."""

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


def config(effort: Effort, seed: int, seeds: int) -> dict[str, Any]:
    """What the run was asked to do (everything results depend on)."""
    return {
        "effort": effort.name,
        "seed": seed,
        "seeds": seeds,
        "dqn_seeds": min(seeds, effort.dqn_seeds),
        "steps": effort.steps,
        "dqn_steps": effort.dqn_steps,
        "dqn_options": baselines.DQN_OPTIONS,
        "generation_cap": effort.generations,
        "long_run_steps": effort.long_run_steps,
        "sensitivity_seeds": effort.sensitivity_seeds,
        "damage_seeds": effort.damage_seeds,
        "damage_generations": effort.damage_generations,
        "body_steps": effort.body_steps,
        "physics_seeds": effort.physics_seeds,
        "transfer_seeds": min(seeds, effort.transfer_seeds),
        "agreement_pairs": effort.agreement_pairs,
        "gif_steps": effort.gif_steps,
    }


def numbers(value: Any) -> Any:
    """``value`` without the report's texts (what results.json keeps)."""
    if isinstance(value, dict):
        return {k: numbers(v) for k, v in value.items() if k not in TEXTS}
    if isinstance(value, list):
        return [numbers(v) for v in value]
    return value


def results(settings: dict, stages: dict[str, Any]) -> dict[str, Any]:
    """The headline numbers of every section (results.json)."""
    paper, run = stages["Figure 3"], stages["Figures 5 and 6"]
    files = [f for stage in stages.values() for f in stage["files"]]
    damaged = stages["noise and damage"]
    return {
        "format": FORMAT,
        "version": FORMAT_VERSION,
        "config": settings,
        "figure3": numbers(paper["figure3"]),
        "beyond": numbers(paper["beyond"]),
        "figure5": numbers(run["figure5"]),
        "figure6": numbers(run["figure6"]),
        "baselines": baselines.headline(stages["baselines"]["rows"]),
        "sensitivity": stages["sensitivity"]["rows"],
        "damage": {
            variant: {"optimum": list(damaged["optima"][variant]), **baselines.headline(rows)}
            for variant, rows in damaged["tables"].items()
        },
        "physics": numbers({k: v for k, v in stages["physics"].items() if k != "files"}),
        "files": sorted({*files, *FILES.values()}),
    }


def command(settings: dict) -> str:
    flag = {"full": "", "quick": " --quick", "smoke": " --smoke"}[settings["effort"]]
    return f"hexapod reproduce{flag} --seed {settings['seed']} --n-seeds {settings['seeds']}"


def section_figure3(data: dict) -> str:
    states = data["joint_states"]
    ours = (
        f"φ_tripod (our GA's best, {data['generations']} generations, seed {data['ga_seed']}) "
        f"reaches the tripod from **{data['reach_states']}/{states} = "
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
            f"**Below the paper's 98.4%**: the GA stopped at this effort's cap of "
            f"{data['generations']} generations before reaching the symmetry bound "
            f"{data['symmetry_bound_states']}/{states} = {percent(data['symmetry_bound'])} (the "
            "paper's 98.4%); a full run (no --quick / --smoke) goes on until it does."
        )
    gait = block(f"{data['gait']}\n{data['cycle']}")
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

{block(data["attractors"])}"""


def section_beyond(data: dict, fig3: dict) -> str:
    states = data["joint_states"]
    flips = "\n".join(f"- {flip}" for flip in data["flips"]) or "- (none)"
    steps = " -> ".join(str(n) for n in data["history_states"])
    if data["reach_states"] < states:
        steps += (
            f" (**short of all {states}**: this effort caps the search at {data['sweeps']} "
            "sweep(s), or no single change helped; a full run goes on)"
        )
    return f"""## Past the paper's 98.4%: six unshared tables reach the tripod from every start

The symmetry bound binds only controllers whose mirrored legs share a table (the paper's Q_f, Q_c,
Q_r). Given six tables, one per leg, φ_tripod (its role tables copied to both legs of each pair:
the same controller, {data["start_states"]}/{states}) needs only a local search: each sweep tries
every single change of one leg's action at one observation (all {data["genes"]} of them, scored
exactly) and keeps the best. The reach went {steps} joint states in {data["sweeps"]} sweep(s):
**{data["reach_states"]}/{states} = {percent(data["reach_fraction"])}**, against the symmetry
bound's {fig3["symmetry_bound_states"]}/{states} = {percent(fig3["symmetry_bound"])} for shared
tables. The changes (a leg, what it observes in its egocentric order, its action before -> after):

{flips}

In a mirror-symmetric state every leg sees its partner in its own zone, and two legs sharing a
table must act alike; with their own tables one leg of a pair can act differently there, which
breaks the symmetry. From the symmetric start {data["symmetric_start"]} (the one with the longest
way in):

{block(data["gait"])}
![unshared gait](beyond_gait.png)

![basin portrait of the tripod, six unshared tables](beyond_portrait.png)

{block(data["attractors"])}"""


def why_cooperative_differs(rows: Sequence[Row]) -> str:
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
            ["the greedy controller after learning (long run)", "", f"{greedy:.3g}"],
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


def section_figure6(windows: Sequence[dict], data: dict) -> str:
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
    return f"""## Figure 6: gait diagrams at four times of the run

{beside}
{measured}
{trend} {nature}

Each window starts an episode (BCBCBC) every 10 columns; `X` in the `fall` row marks a column the
robot fell into.

{texts}"""


def _ranked(row: Row) -> str:
    return f"{learner_name(row.learner)} {row.summary['return_ratio'][0]:.3g}"


def dqn_settings(settings: dict) -> str:
    options = ", ".join(f"{k}={v}" for k, v in settings["dqn_options"].items())
    return (
        f" The DQN baselines (Stable-Baselines3's DQN) get {settings['dqn_seeds']} seed(s) of "
        f"{settings['dqn_steps']} robot steps with {options}; their other hyperparameters are "
        "the defaults of agents.dqn (the README says why these)."
    )


def section_baselines(rows: Sequence[Row], settings: dict, commands: str = "") -> str:
    learned = sorted(
        (r for r in rows if r.learner not in (OPTIMUM, RANDOM)),
        key=lambda r: -r.summary["return_ratio"][0],
    )
    ranking = ", ".join(_ranked(r) for r in learned)
    random = next(r for r in rows if r.learner == RANDOM)
    dqn = dqn_settings(settings) if any(baselines.is_dqn(r.learner) for r in learned) else ""
    return f"""## Baselines: the same experiment for every per-step learner

Every learner that learns per step gets the Figure 5 experiment (Kafka, 10-step episodes from
BCBCBC, the paper's linear p_explore, {settings["steps"]} steps), over {settings["seeds"]} seeds
from {settings["seed"]}. Scored exactly: the greedy controller's 10-step return from BCBCBC as a
fraction of the DP optimum (60 clicks), and its speed over a {settings["long_run_steps"]}-step run.
The paper has no such table; it ran one learner once.{dqn}

{baselines.markdown(rows)}
By mean return ratio: {ranking}. Random lookup tables (one per seed) fall on
{percent(random.summary["fall_rate"][0])} of their steps.

{commands}
![learning curves of every learner, with the DP optimum](baselines_curves.png)

![scores of every learner over its seeds](baselines_scores.png)
"""


def section_sensitivity(rows: Sequence[dict]) -> str:
    paper = rows[0]
    near = sensitivity.closest(rows)
    reproduced = [r for r in rows if r["speed_mean"] >= sensitivity.GOOD * PAPER_SPEED]
    cells = [
        [
            sensitivity.FACTOR_NAMES.get(r["varied"], "the paper's setting"),
            f"{r['gamma']:g}",
            f"{r['initial_value']:g}",
            f"{r['p0']:g}",
            f"{r['fall_penalty']:g}",
            baselines.cell(_interval(r, "return_ratio"), 3),
            f"{r['good_return_fraction']:.2f}",
            baselines.cell(_interval(r, "speed"), 2),
            f"{r['good_speed_fraction']:.2f}",
            f"{r['optimal_gain']:g}",
        ]
        for r in rows
    ]
    header = [
        "varied",
        "γ",
        "initial Q",
        "p_explore from",
        "fall penalty",
        "greedy return / optimum",
        "seeds ≥ 0.9",
        "long-run speed",
        f"seeds ≥ {sensitivity.GOOD * PAPER_SPEED:g} clicks/step",
        "DP optimum (clicks/step)",
    ]
    which = (
        "the paper's own setting"
        if near is paper
        else f"{sensitivity.label(near['varied'], sensitivity.Setting(**_setting(near)))}"
    )
    if reproduced:
        verdict = (
            f"{len(reproduced)} setting(s) reproduce the paper's claim on average (a mean speed "
            f"of at least {sensitivity.GOOD * PAPER_SPEED:g} clicks/step)."
        )
    else:
        verdict = (
            "**No setting reproduces it**: none brings the mean long-run speed to "
            f"{sensitivity.GOOD * PAPER_SPEED:g} clicks/step (0.9 of the tripod's); the best "
            f"lets {near['good_speed_fraction']:.0%} of its seeds walk that fast."
        )
    return f"""## Sensitivity: what the paper leaves open

Cooperative Q-learning in the Figure 5 experiment, one factor at a time around the paper's
setting as we read it (γ 0.9, Q from 0, p_explore from 1, a fall costing one stroke),
{paper["seeds"]} seeds per setting learned in one batch. The initial Q levels are the bounds of a
discounted return (rewards lie in [-12, 12] clicks: ±120 at γ 0.9). A fall penalty changes the
task, so each setting's return is scored against its own DP optimum; speed is distance walked per
step, as the paper's odometer measures it. (`sensitivity.csv` has every number.)

{table(header, cells, align="lrrrrlrlrr")}
![sensitivity of cooperative Q-learning](sensitivity.png)

The setting closest to the paper's "around 6 clicks/step" is {which}, at {near["speed_mean"]:.2f}
[{near["speed_low"]:.2f}, {near["speed_high"]:.2f}] clicks/step. {verdict}
"""


def _setting(row: dict) -> dict:
    return {k: row[k] for k in ("gamma", "initial_value", "p0", "fall_penalty")}


def _interval(row: dict, metric: str) -> tuple[float, float, float]:
    """A sensitivity row's mean of ``metric`` and its interval: ``(mean, low, high)``."""
    return row[f"{metric}_mean"], row[f"{metric}_low"], row[f"{metric}_high"]


def divergence(tables: dict[str, list[Row]], optima: dict[str, tuple]) -> str:
    """What the 10-step return and the long run say under action failures, in numbers."""
    noisy = tables.get("p_fail 0.1")
    if not noisy:
        return ""
    learners = [r for r in noisy if r.learner not in (OPTIMUM, RANDOM, "ga")]
    best = max(learners, key=lambda r: r.summary["return_ratio"][0])
    gain = optima["p_fail 0.1"][1]
    still = [r.summary["standstill"][0] for r in learners]
    clean = {r.learner: r for r in tables.get("no damage", [])}
    before = clean.get(best.learner)
    was = f" (without failures: {before.summary['speed'][0]:.2f})" if before else ""
    return (
        "Under action failures the 10-step return and the long-run speed part ways: "
        f"{learner_name(best.learner)} keeps {best.summary['return_ratio'][0]:.2f} of the "
        f"optimal 10-step return but walks {best.summary['speed'][0]:.2f} clicks/step in the "
        f"long run{was}, against the optimum's {gain:.2f}, and the tabular learners spend "
        f"{100 * min(still):.0f}-{100 * max(still):.0f}% of the long run standing still. Their "
        "tables were learned on episodes that all start from BCBCBC and follow a few "
        "trajectories; a failed step takes the robot off them, into joint states where every "
        "leg's table says stay: entries never updated (a tie, which goes to action 0, stay) or "
        "updated mostly with the falls of exploring from there. A leg that stays cannot fail, so "
        "the robot stands there for good. "
        "Ten steps from BCBCBC seldom get that far. The GA's speed fitness is exact on the "
        "noiseless robot (every start, no failures), so its controllers are not trained for "
        "failures either."
    )


def section_damage(data: dict) -> str:
    return f"""## The learners under noise and damage

The baselines again on four variants of Kafka: every action failing with probability 0.1 (the leg
stays), and one leg stuck (it keeps its zone from BCBCBC and ignores its actions) for each leg
role. Every tabular learner, and the GA with the speed fitness (the mean long-run clicks per step
over all starts, falls penalised; with a leg stuck it refuses the tripod as a target, which no
controller can walk), mirrored legs sharing tables as in the baselines, each scored exactly
against the variant's own DP optimum (the expected values under action failures). The tabular
learners learn batched over seeds, action failures included (agents.batched: one random generator
per robot, so each seed's run is the one it would be alone).

{data["markdown"]}
![scores under noise and damage](damage.png)

{divergence(data["tables"], data["optima"])}
"""


def markdown(settings: dict, data: dict, stages: dict[str, Any]) -> str:
    rows = stages["baselines"]["rows"]
    coop = next((r for r in rows if r.learner == LEARNER), None)
    f3, f5 = stages["Figure 3"]["figure3"], data["figure5"]
    windows = stages["Figures 5 and 6"]["figure6"]
    beyond = stages["Figure 3"]["beyond"]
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
            f"symmetry bound {percent(f3['symmetry_bound'])}); with six unshared tables "
            f"{beyond['reach_states']}/{beyond['joint_states']}",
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
            f"{windows[-1]['distinct_gaits']} different gaits in the last "
            f"{windows[-1]['episodes']} episodes (first window: {windows[0]['distinct_gaits']}); "
            f"the greedy gait {tripod}",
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
    rows_s = stages["sensitivity"]["rows"]
    near = sensitivity.closest(rows_s)
    factor = sensitivity.FACTOR_NAMES.get(near["varied"], "the paper's setting")
    level = "" if near["varied"] == "paper" else f" {near[near['varied']]:g}"
    claims.append(
        [
            f"cooperative Q-learning's speed, whatever γ, initial Q, p_explore's start and the "
            f"fall cost ({rows_s[0]['seeds']} seeds each)",
            "(left open)",
            f"at most {near['speed_mean']:.2f} clicks/step ({factor}{level}); "
            f"{near['good_speed_fraction']:.0%} of its seeds at "
            f"{sensitivity.GOOD * PAPER_SPEED:g} or more",
        ]
    )
    noisy = stages["noise and damage"]["tables"].get("p_fail 0.1")
    if noisy:
        learned = [r for r in noisy if r.learner not in (OPTIMUM, RANDOM, "ga")]
        claims.append(
            [
                "the tabular learners with 10% of the actions failing",
                "-",
                f"10-step return up to {max(r.summary['return_ratio'][0] for r in learned):.2f} "
                f"of the optimum, long-run speed up to "
                f"{max(r.summary['speed'][0] for r in learned):.2f} of "
                f"{stages['noise and damage']['optima']['p_fail 0.1'][1]:.2f} clicks/step",
            ]
        )
    claims += physics_report.claims(stages["physics"])
    summary = table(["claim", "paper", "this reproduction"], claims)
    files = "\n".join(f"- `{name}`" for name in data["files"])
    return f"""# Reproduction: "{TITLE}"

Barfoot, Earon & D'Eleuterio. Regenerated by `{command(settings)}` (effort
`{settings["effort"]}`); every number below is simulated (not on the robot): on the kinematic
treadmill model that the README describes, and in the last section on its MuJoCo body; the same
seed gives the same files.

{summary}
{section_figure3(f3)}
{section_beyond(beyond, f3)}
{section_figure5(f5, rows)}
{section_figure6(windows, f5)}
{section_baselines(rows, settings, stages["baselines"]["commands"])}
{section_sensitivity(stages["sensitivity"]["rows"])}
{section_damage(stages["noise and damage"])}
{physics_report.section(stages["physics"])}
## Files

{files}
"""


def write(
    out: Path, effort: Effort, seed: int, seeds: int, stages: dict[str, Any]
) -> dict[str, Any]:
    """Write report.md and results.json; returns the results."""
    settings = config(effort, seed, seeds)
    data = results(settings, stages)
    write_json(out / FILES["results"], data)
    write_text(out / FILES["report"], markdown(settings, data, stages))
    return data
