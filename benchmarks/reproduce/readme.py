"""The README's figures of a reproduction, generated from its results.json.

The README holds each generated block between two marker comments,
``<!-- reproduction: NAME -->`` and ``<!-- /reproduction: NAME -->``; :func:`rewrite` replaces
what lies between them with :func:`blocks`' text for ``NAME``, so that every number the README
quotes from a reproduction is the one in ``docs/results.json`` (``hexapod readme`` writes it,
``hexapod readme --check`` says where they differ).
"""

from __future__ import annotations

import re
from collections.abc import Callable, Sequence

from agents.registry import TABULAR_LEARNERS
from benchmarks.reproduce import physics_report, sensitivity
from benchmarks.reproduce.baselines import IDS, OPTIMUM
from benchmarks.reproduce.experiments import continuous, deep_baselines, noise, search
from benchmarks.reproduce.kafka import PAPER_SPEED, START
from benchmarks.reproduce.markdown import percent
from benchmarks.reproduce.physics import BODY, MODEL
from benchmarks.reproduce.report import FORMAT, FORMAT_VERSION, command
from benchmarks.sweep.plots import learner_name

MARKER = re.compile(
    r"(<!-- reproduction: (?P<name>[a-z_]+) -->\n)(?P<body>.*?)(<!-- /reproduction: (?P=name) -->)",
    re.DOTALL,
)
"""A generated block of the README: its opening marker, its text, its closing marker."""
NOISY, STUCK = "p_fail_0.1", ("front_leg_stuck", "centre_leg_stuck", "rear_leg_stuck")
"""The damage experiment's variants the model table quotes."""
OPTIMUM_ID = IDS[OPTIMUM]
FAILING = f"{100 * noise.P_FAIL:g}%"
"""The failure rate of the noisy variant and of the noise experiment, in words."""
NOISE_LEARNER = learner_name(noise.LEARNER)
"""The learner of the noise experiment's protocols."""


def rows(header: str, cells: Sequence[Sequence[str]]) -> str:
    """Return a README table: ``| | paper | here |`` over the rows ``cells`` (claim, paper,
    here)."""
    lines = [f"| | paper | {header} |", "|---|---|---|"]
    lines += ["| " + " | ".join(row) + " |" for row in cells]
    return "\n".join(lines) + "\n"


def claim(what: str, paper: str, here: str) -> list[list[str]]:
    """Return one row of a table of :func:`rows`, as the row functions return them."""
    return [[what, paper, here]]


def _ratio(table: dict, name: str) -> float:
    return table[name]["return_ratio"]["mean"]


def _learners(table: dict) -> list[str]:
    """The tabular learners in a table of the baselines or of a damaged variant."""
    return [name for name in table if name in TABULAR_LEARNERS]


def figure_rows(results: dict) -> list[list[str]]:
    """Figure 3, past it, the optimum and Figure 5's cooperative Q-learning."""
    fig3, fig5, base = results["figure3"], results["figure5"], results["baselines"]
    beyond, states = fig3["beyond"], fig3["joint_states"]
    bound, symmetric = fig3["symmetry_bound_states"], states - fig3["symmetry_bound_states"]
    reach = f"{fig3['reach_states']}/{states} = {percent(fig3['reach_fraction'])}, " + (
        f"exactly the mirror-symmetry bound ({symmetric} symmetric joint states can never reach it)"
        if fig3["reached_bound"]
        else f"below the mirror-symmetry bound {bound}/{states}"
    )
    unshared = (
        f"{beyond['reach_states']}/{states} after a local search from it "
        f"({len(beyond['flips'])} changed table entries)"
    )
    if beyond["reach_states"] == states:
        unshared += ": the bound is the sharing's, not the robot's"
    return [
        ["GA tripod controller, starts reaching the tripod (Cruse)", "98.4%", reach],
        ["the same controller with six unshared tables", "-", unshared],
        [
            "optimal speed, 3 zones (Kafka)",
            "tripod, about 6 clicks/step",
            f"{fig5['optimal_gain']:.1f} by dynamic programming; best 10-step return "
            f"{fig5['optimal_return']:g}",
        ],
        [
            "cooperative Q-learning after 3000 steps",
            "close to the tripod",
            f"{fig5['final_slope']:.1f} clicks/step (odometer slope), greedy controller "
            f"{fig5['greedy_speed']:.1f}; greedy return {_ratio(base, 'cooperative_q'):.2f} of "
            f"the optimum over {base['cooperative_q']['seeds']} seeds",
        ],
    ]


def baselines_rows(results: dict) -> list[list[str]]:
    """Return the other tabular learners and the DQNs on the same experiment, a ratio each."""
    base = results["baselines"]
    tabular = [name for name in _learners(base) if name != "cooperative_q"]
    dqns = ["central_dqn", "shared_dqn"]
    return [
        [
            " / ".join(learner_name(name) for name in tabular) + ", same experiment",
            "-",
            " / ".join(f"{_ratio(base, name):.2f}" for name in tabular)
            + f" of the optimum over {base[tabular[0]]['seeds']} seeds",
        ],
        [
            "SB3 DQN, central / parameter-shared on the legs",
            "-",
            " / ".join(f"{_ratio(base, name):.2f}" for name in dqns)
            + f" of the optimum over {base[dqns[0]]['seeds']} seeds",
        ],
    ]


def _shares(data: dict, variant: str = "Kafka") -> list[dict]:
    return [row for row in data["rows"] if row["variant"] == variant]


def best_share(data: dict) -> dict:
    """Return the seeds_at_optimum row of its best learner and setting on Kafka."""
    best = data["best"]
    return next(
        row
        for row in _shares(data)
        if (row["learner"], row["options"]) == (best["learner"], best["options"])
    )


def _share(row: dict) -> str:
    return (
        f"{row['at_optimum']}/{row['seeds']} = {row['share']:.2f} "
        f"[{row['share_low']:.2f}, {row['share_high']:.2f}]"
    )


def seeds_row(results: dict) -> list[list[str]]:
    """Return the share of seeds at the optimum of the best learner and setting, and the paper's."""
    data = results["seeds_at_optimum"]
    best = best_share(data)
    paper = next(r for r in _shares(data) if r["learner"] == "cooperative_q" and not r["options"])
    return claim(
        "seeds whose greedy controller is optimal (Kafka), the best learner and setting",
        "-",
        f"{best['label']}: {_share(best)} (95% Wilson interval); the paper's cooperative Q "
        f"{paper['at_optimum']}/{paper['seeds']}",
    )


def _best_cooperative_q_row(searched: str, found: str) -> list[list[str]]:
    """Return the row of the best cooperative Q-learning among ``searched`` against the paper's
    speed, ``found`` being what this reproduction measured."""
    return claim(f"cooperative Q-learning, the best of {searched}", "about 6 clicks/step", found)


def search_row(results: dict) -> list[list[str]]:
    """Return the TPE search's best trial, that setting on fresh seeds, and whether it reaches 6."""
    data = results["search"]
    best, fresh = data["best"], data["best_held_out"]
    verdict = "it reaches" if data["reaches_paper_speed"] else "no trial reaches"
    return _best_cooperative_q_row(
        f"a TPE search over every open choice ({data['trials']} trials x {data['seeds']} seeds)",
        f"trial {best['trial']}: {best['speed_mean']:.1f} clicks/step, on "
        f"{fresh['seeds']} fresh seeds {fresh['speed_mean']:.1f} "
        f"[{fresh['speed_low']:.1f}, {fresh['speed_high']:.1f}]; {verdict} "
        f"{sensitivity.GOOD * PAPER_SPEED:g} ({sensitivity.GOOD:g} of {PAPER_SPEED:g})",
    )


def _protocols(results: dict) -> tuple[dict, dict, dict, dict]:
    """The noise experiment's rows: the paper's protocol, random starts alone, the long budget
    alone, both (the protocol proposed)."""
    today, starts, long, proposed = results["noise"]["protocols"]
    return today, starts, long, proposed


def noise_row(results: dict) -> list[list[str]]:
    """Return the noise experiment's protocol against the paper's, under action failures."""
    today, _, _, proposed = _protocols(results)
    n, target = proposed["seeds"], results["noise"]["target"]
    return claim(
        f"{NOISE_LEARNER} with actions failing {FAILING} of the time, trained from random "
        f"starts for {proposed['steps']} steps",
        "-",
        f"holds {proposed['ratio_mean']:.2f} [{proposed['ratio_low']:.2f}, "
        f"{proposed['ratio_high']:.2f}] of the optimum's long-run reward per step over {n} "
        f"seeds ({proposed['seeds_at_target']}/{n} at {target:g} or more); the paper's "
        f"protocol (from {START}, {today['steps']} steps) {today['ratio_mean']:.2f}",
    )


def _best(rows_: Sequence[dict]) -> dict:
    return sensitivity.closest(rows_)


def _level(row: dict) -> str:
    """The sensitivity setting of ``row`` in words (``γ = 0.3``, ``the paper's setting``)."""
    if row["varied"] == "paper":
        return "the paper's setting"
    name = {"gamma": "γ", "initial_value": "initial Q", "p0": "p_explore from"}
    return f"{name.get(row['varied'], 'fall penalty')} = {row[row['varied']]:g}"


def sensitivity_row(results: dict) -> list[list[str]]:
    table = results["sensitivity"]
    near = _best(table)
    good = sensitivity.GOOD * PAPER_SPEED
    reproduced = any(row["speed_mean"] >= good for row in table)
    verdict = "some setting reproduces 6" if reproduced else "no setting reproduces 6"
    return _best_cooperative_q_row(
        "γ, initial Q, p_explore start and fall cost",
        f"{_level(near)}: {near['speed_mean']:.1f} clicks/step over {near['seeds']} seeds; "
        f"{verdict}",
    )


def noisy_rows(results: dict) -> list[list[str]]:
    """Return the tabular learners of the damage experiment with actions failing (none without
    it)."""
    noisy = results["damage"].get(NOISY)
    if not noisy:
        return []
    learners = _learners(noisy)
    best = max(learners, key=lambda name: _ratio(noisy, name))
    speed = max(noisy[name]["speed"]["mean"] for name in learners)
    still = [noisy[name]["standstill"]["mean"] for name in learners]
    return claim(
        f"every tabular learner with actions failing {FAILING} of the time",
        "-",
        f"the 10-step return holds up ({learner_name(best)} {_ratio(noisy, best):.2f} of the "
        f"optimum), the long run collapses (at most {speed:.2f} of the optimum's "
        f"{noisy[OPTIMUM_ID]['speed']['mean']:.2f} clicks/step): "
        f"{100 * min(still):.0f}-{100 * max(still):.0f}% of it standing still",
    )


def stuck_rows(results: dict) -> list[list[str]]:
    """Return the damage experiment's stuck legs in a row (none without them)."""
    stuck = [results["damage"][variant] for variant in STUCK if variant in results["damage"]]
    if not stuck:
        return []
    best = [max(_ratio(t, name) for name in _learners(t)) for t in stuck]
    names = _learners(stuck[0])
    fastest = max(names, key=lambda n: sum(t[n]["speed"]["mean"] for t in stuck))
    speeds = [t[fastest]["speed"]["mean"] for t in stuck]
    gain = max(t[OPTIMUM_ID]["speed"]["mean"] for t in stuck)
    return claim(
        "one leg stuck (front, centre or rear)",
        "-",
        f"the best learners keep {min(best):.2f}-{max(best):.2f} of the optimal return "
        f"({learner_name(fastest)} walks {min(speeds):.1f}-{max(speeds):.1f} of "
        f"{gain:.1f} clicks/step)",
    )


MODEL_ROWS = (
    figure_rows,
    baselines_rows,
    seeds_row,
    sensitivity_row,
    search_row,
    noisy_rows,
    noise_row,
    stuck_rows,
)
"""The model table's rows, each function's in turn."""


def model_table(results: dict) -> str:
    """Return the kinematic model's findings: Figure 3, past it, Figure 5, the baselines, the seeds
    at the optimum, the sensitivity and the search, noise and damage."""
    cells = [row for make in MODEL_ROWS for row in make(results)]
    intro = wrap(
        f"On the kinematic treadmill model (seed {results['config']['seed']}, "
        f"`{command(results['config'])}`; every score exact, no sampling):"
    )
    return f"{intro}\n{rows('here', cells)}"


def body_table(results: dict) -> str:
    """Return the MuJoCo body's findings: the physics experiment's claims."""
    physics = results["physics"]
    how = (
        "with its defaults the body draws no random number, so each controller's score is one walk"
        if physics["deterministic"]
        else f"each controller's score is the mean of {physics['rollouts']} seeded walks"
    )
    intro = wrap(f"On its MuJoCo body (the same run, the report's physics section; {how}):")
    cells = physics_report.claims(physics) + body_seeds_rows(results)
    return f"{intro}\n{rows('here', cells)}"


def body_seeds_rows(results: dict) -> list[list[str]]:
    """Return the share of the tables learned on the body that are optimal on the model (none if the
    run learned nothing there)."""
    learned = results["body_seeds"]["rows"]
    if not learned:
        return []
    shares = ", ".join(
        f"{learner_name(row['learner'])} {row['at_optimum']}/{row['seeds']}" for row in learned
    )
    return claim("the tables learned on the body, seeds optimal on the model", "-", shares)


def _mean(line: dict, scored: str) -> float:
    return line[scored]["return_ratio"]["mean"]


def body_findings(results: dict) -> str:
    """Return the body against the model, in words: what the tables keep, the rankings, the
    falls."""
    physics = results["physics"]
    tripod = physics["tripods"][0]
    lines = [line for line in physics["lines"] if line["learned_on"] == MODEL]
    kept = [
        line
        for line in lines
        if line[BODY]["return_ratio"]["mean"] < line[MODEL]["return_ratio"]["mean"]
    ]
    parts = []
    if lines:
        parts.append(
            f"Tables learned on the model keep less of the optimum on the body for "
            f"{'all' if len(kept) == len(lines) else f'{len(kept)} of the'} {len(lines)} tabular "
            "learners, as the DP tripod's policy itself does "
            f"({tripod[BODY]['return_ratio']:.2f})."
        )
    learned = results["body_seeds"]["rows"]
    if learned:
        best = max(learned, key=lambda row: row["body_ratio"])
        parts.append(
            f"Learned on the body itself ({best['seeds']} seeds per tabular learner, the "
            f"baselines' first), the best, {learner_name(best['learner'])}, keeps "
            f"{best['body_ratio']:.2f} [{best['body_low']:.2f}, {best['body_high']:.2f}] of the "
            f"optimum there (95% bootstrap interval), and {best['at_optimum']}/{best['seeds']} of "
            "its tables are optimal on the model."
        )
    if len(physics["rankings"]) > 1:
        parts.append(physics_report.ranking_sentence(physics))
    three = physics["agreement"].get("3 zones")
    if three:
        parts.append(
            f"Where the two disagree on random 3-zone steps, the model calls "
            f"{percent(three['missed_falls'])} of them falls that the body stands through, and "
            f"misses {percent(three['extra_falls'])} of the body's falls."
        )
    return wrap(" ".join(parts)) if parts else ""


def sensitivity_findings(results: dict) -> str:
    """Return the sensitivity study in a sentence: its levels, the best speed, the seeds that
    walk."""
    table = results["sensitivity"]
    levels = {
        factor: sorted({row[factor] for row in table})
        for factor in ("gamma", "initial_value", "p0", "fall_penalty")
    }
    near = _best(table)
    share = max(row["good_speed_fraction"] for row in table)

    def listed(values: Sequence[float]) -> str:
        words = [f"{v:g}" for v in values]
        return ", ".join(words[:-1]) + f" or {words[-1]}" if len(words) > 1 else words[0]

    reproduced = any(row["speed_mean"] >= sensitivity.GOOD * PAPER_SPEED for row in table)
    opening = (
        "Some setting the paper leaves open reaches it"
        if reproduced
        else ("No setting the paper leaves open fixes that")
    )
    return wrap(
        f"{opening}: over {near['seeds']} seeds each, γ in "
        f"{{{', '.join(f'{g:g}' for g in levels['gamma'])}}}, Q starting at "
        f"{listed(levels['initial_value'])}, `p_explore` from {listed(levels['p0'][::-1])} "
        f"and a fall costing {listed(levels['fall_penalty'])} stroke, the best mean long-run "
        f"speed is {near['speed_mean']:.1f} clicks/step ({_level(near)}), and at most "
        f"{share:.0%} of the seeds walk at {sensitivity.GOOD:g} of the tripod's speed."
    )


def agreement_findings(results: dict) -> str:
    """How far the body and the model agree, in a sentence per number of zones."""
    agreement = results["physics"]["agreement"]
    if not agreement:
        return ""
    cases = list(agreement.items())
    pairs = cases[0][1]["pairs"]
    falls = " and ".join(
        f"{a['fall_agreement']:.0%} {'of the pairs ' if i == 0 else ''}with {name.split()[0]}"
        + (" zones" if i == 0 else "")
        + f" (chance: {a['chance']:.0%})"
        for i, (name, a) in enumerate(cases)
    )
    rewards = " and ".join(physics_report.correlation(a["reward_correlation"]) for _, a in cases)
    clicks = " and ".join(physics_report.correlation(a["clicks_correlation"]) for _, a in cases)
    return wrap(
        f"Over {pairs} random (joint state, joint action) pairs the kinematic model and the body "
        f"agree on falling in {falls}; the rewards correlate at {rewards} ({clicks} for the "
        "distance of the steps where neither falls)."
    )


def _fixed(x: float) -> str:
    """``x`` to two decimals, with no sign on a zero (``-0.00`` is ``0.00``)."""
    text = f"{x:.2f}"
    return text.lstrip("-") if float(text) == 0 else text


def _listed(words: Sequence[str]) -> str:
    """``a``, ``a and b``, ``a, b and c``."""
    return ", ".join(words[:-1]) + f" and {words[-1]}" if len(words) > 1 else "".join(words)


def seeds_findings(results: dict) -> str:
    """Return the share of seeds at the optimum, per learner and setting, in a paragraph."""
    data = results["seeds_at_optimum"]
    steps = results["config"]["budgets"]["seeds_at_optimum"]["steps"]
    kafka = _shares(data)
    defaults = [row for row in kafka if not row["options"]]
    tuned = sorted((row for row in kafka if row["options"]), key=lambda row: -row["share"])
    cruse = _shares(data, "Cruse")
    text = (
        f"How many seeds walk optimally: the paper's experiment ({steps} steps, one table per leg "
        f"role, linear `p_explore`) for {kafka[0]['seeds']} seeds per learner and setting; a seed "
        "counts when its greedy controller's return is exactly the optimum's (95% Wilson "
        "intervals). At their defaults, "
        + _listed(
            [f"{learner_name(r['learner'])} {r['at_optimum']}/{r['seeds']}" for r in defaults]
        )
        + " seeds reach it."
    )
    if tuned:
        text += (
            " With their own hyperparameters searched on Kafka, "
            + _listed([f"{r['label']} {_share(r)}" for r in tuned])
            + "."
        )
    if cruse:
        low, high = (f(cruse, key=lambda row: row["mean_ratio"]) for f in (min, max))
        at = sum(row["at_optimum"] for row in cruse)
        text += (
            f" On Cruse (4 zones, sparse coupling, every start scored) {at} of the "
            f"{sum(row['seeds'] for row in cruse)} seeds are optimal from every start (a "
            "mirror-symmetric start stays symmetric under tables that mirrored legs share); "
            "the learners' mean return ratios there run from "
            + " to ".join(
                f"{_fixed(r['mean_ratio'])} ({learner_name(r['learner'])})" for r in (low, high)
            )
            + "."
        )
    return wrap(text)


def search_findings(results: dict) -> str:
    """Return the TPE search of the paper's algorithm, its best trial and that setting on fresh
    seeds."""
    data = results["search"]
    budget = results["config"]["budgets"]["search"]
    best, fresh, paper = data["best"], data["best_held_out"], data["paper_setting"]
    good = sensitivity.GOOD * PAPER_SPEED
    fast = f"{good:g} clicks/step ({sensitivity.GOOD:g} of the tripod's)"
    verdict = (
        f"The best trial walks at least {fast} on the searched seeds"
        if data["reaches_paper_speed"]
        else f'No trial walks {fast} on average, so the paper\'s "around {PAPER_SPEED:g}" is '
        "not reproduced by any setting of its algorithm found here"
    )
    return wrap(
        f"Searching every open choice together (optuna's TPE, seeded "
        f"{results['config']['seed']}: γ, the initial Q, `p_explore`'s start, end and the share "
        "of the run it falls over, the fall penalty, and a table per leg role or per leg), "
        f"{data['trials']} trials of {data['seeds']} seeds each ({budget['steps']} steps, the "
        f"long-run speed over {budget['long_run_steps']} steps; the first trial the paper's "
        f"setting, {paper['speed_mean']:.1f} clicks/step): the best, trial {best['trial']}, "
        f"walks {best['speed_mean']:.2f} [{best['speed_low']:.2f}, {best['speed_high']:.2f}] "
        f"clicks/step with {search.describe(best)}; learned again on {fresh['seeds']} fresh "
        f"seeds it walks {fresh['speed_mean']:.2f} [{fresh['speed_low']:.2f}, "
        f"{fresh['speed_high']:.2f}]. {verdict}."
    )


def noise_findings(results: dict) -> str:
    """Return the noise experiment's protocols and its trap analysis, in a paragraph."""
    today, starts, long, proposed = _protocols(results)
    target = results["noise"]["target"]
    return wrap(
        f"With actions failing {FAILING} of the time (Kafka, {NOISE_LEARNER} "
        f"at its default rates, {today['seeds']} seeds per protocol, scored exactly against the "
        f"DP optimum with failures, {today['optimal_gain']:.2f} clicks/step), the paper's "
        f"protocol (every episode from {START}, {today['steps']} steps) scores "
        f"{today['ratio_mean']:.2f} of the optimum's long-run reward per step (falls penalised): "
        "its greedy "
        f"controllers stand still {100 * today['standstill_mean']:.0f}% of the long run, in "
        f"traps (joint states where every leg stays, so that no action fails and the robot "
        f"never moves again; {today['traps_mean']:.0f} per controller, "
        f"{100 * today['unvisited_trap_fraction']:.0f}% of them never visited in training). "
        f"Trained from random starts for {proposed['steps']} steps, the same learner holds "
        f"{proposed['ratio_mean']:.2f} [{proposed['ratio_low']:.2f}, "
        f"{proposed['ratio_high']:.2f}] (worst seed {proposed['ratio_min']:.2f}, "
        f"{proposed['seeds_at_target']}/{proposed['seeds']} seeds at {target:g} or more, "
        f"{proposed['traps_mean']:.1f} traps per controller); random starts alone "
        f"({starts['steps']} steps) hold {starts['ratio_mean']:.2f}, the long budget alone "
        f"(from {START}) {long['ratio_mean']:.2f}."
    )


def _robot_minutes(steps: int) -> str:
    return f"{steps * continuous.PERIOD / 60:g}"


def _to(row: dict, share: int) -> str:
    minutes = row[f"minutes_to_{share}"]
    shown = "not reached" if minutes is None else f"{minutes:.1f}"
    return f"{shown} ({row[f'reached_{share}']}/{row['seeds']})"


def _fastest(rows_: dict, names: Sequence[str]) -> tuple[str, int] | None:
    """The learner of ``names`` with the shortest median time to 80% of the DP tripod, else to
    50%, and that share (None: none reaches 50%)."""
    for share in (80, 50):
        timed = [(rows_[n][f"minutes_to_{share}"], n) for n in names if n in rows_]
        timed = [(m, n) for m, n in timed if m is not None]
        if timed:
            return min(timed)[1], share
    return None


def _continuous_name(name: str) -> str:
    return continuous.NAMES.get(name) or learner_name(name)


def _reaches(rows_: dict, name: str, share: int) -> str:
    row = rows_[name]
    return (
        f"{_continuous_name(name)} reaches {share}% in a median "
        f"{row[f'minutes_to_{share}']:.1f} robot-minutes ({row[f'reached_{share}']}/"
        f"{row['seeds']} seeds)"
    )


def _rig_verdict(rig: str, rows_: dict) -> tuple[bool, str]:
    """Whether the discrete face is the faster to learn on ``rig``, and the sentence saying so
    with the times, the ratio, the greedy speeds and the falls."""
    faces = {
        face: [n for n in rows_ if (n in continuous.DISCRETE) == (face == "discrete")]
        for face in ("discrete", "continuous")
    }
    discrete, rival = _fastest(rows_, faces["discrete"]), _fastest(rows_, faces["continuous"])
    best = {
        face: max(names, key=lambda n: rows_[n]["speed_fraction"]) for face, names in faces.items()
    }
    falls = {
        face: min(rows_[n]["falls_per_minute"] for n in names) for face, names in faces.items()
    }
    walks = " and ".join(
        f"{rows_[best[face]]['speed_fraction']:.2f} on the {face} face "
        f"({_continuous_name(best[face])})"
        for face in faces
    )
    ending = (
        f"; the best greedy controllers at the budget walk {walks} of the tripod's speed, and "
        f"the learners falling least fall {falls['discrete']:.1f} "
        f"and {falls['continuous']:.1f} times per robot-minute while learning"
    )
    diverged = sum(row.get("diverged", 0) for row in rows_.values())
    if diverged:
        plural = "s" if diverged > 1 else ""
        ending += f" ({diverged} diverging simulation{plural} among them, counted as falls)"
    if discrete is None:
        return False, f"on the {rig} no discrete learner reaches even 50% of the DP tripod" + ending
    name, share = discrete
    minutes = rows_[name][f"minutes_to_{share}"]
    said = f"on the {rig} {_reaches(rows_, name, share)}"
    if rival is None:
        longest = max(rows_[n]["steps"] for n in faces["continuous"]) * continuous.PERIOD / 60
        return share == 80, (
            f"{said}, no continuous learner even 50% within its budget (up to {longest:g} "
            f"robot-minutes, {longest / minutes:.0f} times as long)" + ending
        )
    other, other_share = rival
    other_minutes = rows_[other][f"minutes_to_{other_share}"]
    holds = minutes < other_minutes and share >= other_share
    ratio = other_minutes / minutes
    how = f"{ratio:.1f} times as long" if ratio >= 1 else f"{1 / ratio:.1f} times sooner"
    return holds, (
        f"{said}; of the continuous learners {_reaches(rows_, other, other_share)} first, "
        f"{how}" + ending
    )


def continuous_findings(results: dict) -> str:
    """Return the continuous experiment's table (per rig and learner) and whether the paper's claim
    holds there, by how much."""
    data = results["continuous"]
    lines = [
        "| rig | learner | face | seeds | budget: steps (robot-min) | robot-min to 50% "
        "(seeds) | robot-min to 80% (seeds) | greedy speed at the budget (/ DP tripod) | "
        "falls per robot-min |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    verdicts = {}
    for rig, rows_ in data["learners"].items():
        for name, row in rows_.items():
            face = "discrete" if name in continuous.DISCRETE else "continuous"
            lines.append(
                f"| {rig} | {_continuous_name(name)} | {face} | {row['seeds']} | {row['steps']} "
                f"({_robot_minutes(row['steps'])}) | {_to(row, 50)} | {_to(row, 80)} | "
                f"{row['speed']:.2f} ({row['speed_fraction']:.2f}) | "
                f"{row['falls_per_minute']:.1f} |"
            )
        verdicts[rig] = _rig_verdict(rig, rows_)
    holding = [rig for rig, (holds, _) in verdicts.items() if holds]
    claim = "The paper's claim (the discrete face learns to walk sooner)"
    if len(holding) == len(verdicts):
        verdict = f"{claim} holds on every rig"
    elif holding:
        verdict = f"{claim} holds on the {_listed(holding)} only"
    else:
        verdict = f"{claim} does not hold here"
    tripods = ", ".join(f"{rig} {speed:.2f}" for rig, speed in data["tripod"].items())
    text = (
        f"Every step is {continuous.PERIOD:g} s of robot time on both faces; the DP tripod walks "
        f"{tripods} clicks/step; a time is a learner's median over its seeds (a seed that never "
        f"gets there counts as never), to the first window of {data['window']} steps whose mean "
        f"reward (clicks less fall penalties) reaches the share of the tripod's speed (the "
        "tabular learners explore until their last step, the paper's schedule falling to 0 over "
        f"the run, so their times are near their budget's end). {verdict}: "
        + "; ".join(sentence for _, sentence in verdicts.values())
        + "."
    )
    return "\n".join(lines) + "\n\n" + wrap(text)


def deep_baselines_findings(results: dict) -> str:
    """Return the deep baselines' env steps to 0.9 of the optimum beside the tabular learners', its
    table and a sentence on the fastest of each kind."""
    rows = results["deep_baselines"]["learners"]
    budget = results["config"]["budgets"]["deep_baselines"]
    tabular = [r for r in rows if r["learner"] in TABULAR_LEARNERS]
    deep = [r for r in rows if r["learner"] not in TABULAR_LEARNERS and r["seeds"]]
    text = (
        f"Env steps on Kafka until a learner's greedy policy first returns 0.9 of the optimum "
        f"(median over seeds; `hexapod reproduce --only deep_baselines`, seed "
        f"{results['config']['seed']}): {budget['seeds']} seeds per deep learner, each at its "
        f"cap; the tabular learners at budgets of "
        f"{_listed([str(steps) for steps in budget['tabular_budgets']])} steps "
        f"({budget['tabular_seeds']} seeds, the paper's arguments)."
    )
    reached = [[r for r in group if r["steps_to_0.9"] is not None] for group in (tabular, deep)]
    if all(reached):
        first, second = (min(group, key=lambda r: r["steps_to_0.9"]) for group in reached)
        times = second["steps_to_0.9"] / first["steps_to_0.9"]
        text += (
            f" The fastest tabular learner, {learner_name(first['learner'])}, needs "
            f"{first['steps_to_0.9']} steps; the fastest deep one, {second['learner']}, "
            f"{second['steps_to_0.9']} ({times:.0f} times as many)."
        )
    return wrap(text) + "\n" + deep_baselines.table(rows)


def wrap(text: str, width: int = 100) -> str:
    """Return ``text`` as lines of at most ``width`` characters (words kept whole), ending in a
    newline."""
    lines, line = [], ""
    for word in text.split():
        if line and len(line) + 1 + len(word) > width:
            lines.append(line)
            line = word
        else:
            line = f"{line} {word}" if line else word
    return "\n".join([*lines, line]) + "\n"


BLOCKS: dict[str, Callable[[dict], str]] = {
    "model": model_table,
    "body": body_table,
    "body_findings": body_findings,
    "sensitivity_findings": sensitivity_findings,
    "search_findings": search_findings,
    "seeds_findings": seeds_findings,
    "noise_findings": noise_findings,
    "agreement": agreement_findings,
    "deep_baselines": deep_baselines_findings,
    "continuous": continuous_findings,
}
"""Each generated block of the README, by the name its markers carry."""
READS = ("figure3", "figure5", "baselines", "seeds_at_optimum", "sensitivity", "search", "damage",
         "noise", "physics", "body_seeds")  # fmt: skip
"""The experiments of a default run whose results the blocks quote (opt-in ones, as
``continuous``, are not in docs/results.json: CI's reproduction, which must make the same file,
runs none; each has its own docs/results-ID.json)."""
RUN_KEYS = ("format", "version", "config", "files")
"""The entries of a results.json that are no experiment's."""


def check_results(results: dict, name: str) -> None:
    """Raise ValueError unless ``results`` (the file ``name``) is a reproduction's results.json of
    this format."""
    if results.get("format") != FORMAT or results.get("version") != FORMAT_VERSION:
        raise ValueError(
            f"{name}: expected a {FORMAT} file of version {FORMAT_VERSION}, got format "
            f"{results.get('format')!r} version {results.get('version')!r}"
        )


def combine(runs: dict[str, dict]) -> dict:
    """Return one results dict from several reproductions' results.json, by file name: the first a
    default run (every experiment of :data:`READS`), each further one adding its experiments (an
    ``--only`` run's) and their budgets, at the same effort and seed.

    Raises:
        ValueError: a file is not a reproduction's, the first lacks an experiment of
            :data:`READS`, a further one differs in effort or seed, or two hold one experiment.
    """
    (first, combined), *more = ((name, dict(data)) for name, data in runs.items())
    check_results(combined, f"--results {first}")
    missing = [name for name in READS if name not in combined]
    if missing:
        raise ValueError(
            f"--results {first}: no {', '.join(missing)} in it (not a default reproduction)"
        )
    config = combined["config"] = {**combined["config"]}
    config["budgets"] = {**config["budgets"]}
    for name, data in more:
        check_results(data, f"--results {name}")
        for key in ("effort", "seed"):
            if data["config"][key] != config[key]:
                raise ValueError(
                    f"--results {name}: {key} {data['config'][key]!r}, but {first} has "
                    f"{config[key]!r}"
                )
        for experiment in data.keys() - RUN_KEYS:
            if experiment in combined:
                raise ValueError(f"--results {name}: {experiment!r} is in an earlier file too")
            combined[experiment] = data[experiment]
            config["budgets"][experiment] = data["config"]["budgets"][experiment]
    return combined


def rewrite(readme: str, results: dict) -> str:
    """Return ``readme`` with every generated block made again from ``results`` (:func:`combine`'s).

    Raises:
        ValueError: a block's name is unknown, or a block of :data:`BLOCKS` has no markers in
            ``readme``.
    """
    found = {match["name"] for match in MARKER.finditer(readme)}
    unknown, absent = found - BLOCKS.keys(), BLOCKS.keys() - found
    if unknown or absent:
        raise ValueError(
            f"README: generated blocks {sorted(found)}, expected {sorted(BLOCKS)} (markers "
            "'<!-- reproduction: NAME -->' ... '<!-- /reproduction: NAME -->')"
        )
    return MARKER.sub(lambda m: f"{m.group(1)}{BLOCKS[m['name']](results)}{m.group(4)}", readme)
