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
from benchmarks.reproduce.kafka import PAPER_SPEED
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


def rows(header: str, cells: Sequence[Sequence[str]]) -> str:
    """A README table: ``| | paper | here |`` over the rows ``cells`` (claim, paper, here)."""
    lines = [f"| | paper | {header} |", "|---|---|---|"]
    lines += ["| " + " | ".join(row) + " |" for row in cells]
    return "\n".join(lines) + "\n"


def _ratio(table: dict, name: str) -> float:
    return table[name]["return_ratio"]["mean"]


def _learners(table: dict) -> list[str]:
    """The tabular learners in a table of the baselines or of a damaged variant."""
    return [name for name in table if name in TABULAR_LEARNERS]


def model_table(results: dict) -> str:
    """The kinematic model's findings: Figure 3, past it, Figure 5, the baselines, the
    sensitivity, noise and damage."""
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
    coop = base["cooperative_q"]
    others = ["hysteretic_q", "independent_q", "distributed_q"]
    dqns = ["central_dqn", "shared_dqn"]
    cells = [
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
            f"the optimum over {coop['seeds']} seeds",
        ],
        [
            "hysteretic / independent / distributed Q, same experiment",
            "-",
            " / ".join(f"{_ratio(base, name):.2f}" for name in others)
            + f" of the optimum over {base[others[0]]['seeds']} seeds",
        ],
        [
            "SB3 DQN, central / parameter-shared on the legs",
            "-",
            " / ".join(f"{_ratio(base, name):.2f}" for name in dqns)
            + f" of the optimum over {base[dqns[0]]['seeds']} seeds",
        ],
        sensitivity_row(results["sensitivity"]),
        *damage_rows(results["damage"]),
    ]
    intro = wrap(
        f"On the kinematic treadmill model (seed {results['config']['seed']}, "
        f"`{command(results['config'])}`; every score exact, no sampling):"
    )
    return f"{intro}\n{rows('here', cells)}"


def _best(rows_: Sequence[dict]) -> dict:
    return sensitivity.closest(rows_)


def _level(row: dict) -> str:
    """The sensitivity setting of ``row`` in words (``γ = 0.3``, ``the paper's setting``)."""
    if row["varied"] == "paper":
        return "the paper's setting"
    name = {"gamma": "γ", "initial_value": "initial Q", "p0": "p_explore from"}
    return f"{name.get(row['varied'], 'fall penalty')} = {row[row['varied']]:g}"


def sensitivity_row(table: Sequence[dict]) -> list[str]:
    near = _best(table)
    good = sensitivity.GOOD * PAPER_SPEED
    reproduced = any(row["speed_mean"] >= good for row in table)
    verdict = "some setting reproduces 6" if reproduced else "no setting reproduces 6"
    return [
        "cooperative Q-learning, the best of γ, initial Q, p_explore start and fall cost",
        "about 6 clicks/step",
        f"{_level(near)}: {near['speed_mean']:.1f} clicks/step over {near['seeds']} seeds; "
        f"{verdict}",
    ]


def damage_rows(damage: dict) -> list[list[str]]:
    """The rows of the noisy variant and of the stuck legs."""
    out = []
    noisy = damage.get(NOISY)
    if noisy:
        learners = _learners(noisy)
        best = max(learners, key=lambda name: _ratio(noisy, name))
        speed = max(noisy[name]["speed"]["mean"] for name in learners)
        still = [noisy[name]["standstill"]["mean"] for name in learners]
        out.append(
            [
                "every tabular learner with actions failing 10% of the time",
                "-",
                f"the 10-step return holds up ({learner_name(best).split(' ')[0]} "
                f"{_ratio(noisy, best):.2f} of the optimum), the long run collapses (at most "
                f"{speed:.2f} of the optimum's {noisy[OPTIMUM_ID]['speed']['mean']:.2f} "
                f"clicks/step): {100 * min(still):.0f}-{100 * max(still):.0f}% of it standing "
                "still",
            ]
        )
    stuck = [damage[variant] for variant in STUCK if variant in damage]
    if stuck:
        best = [max(_ratio(t, name) for name in _learners(t)) for t in stuck]
        names = _learners(stuck[0])
        fastest = max(names, key=lambda n: sum(t[n]["speed"]["mean"] for t in stuck))
        speeds = [t[fastest]["speed"]["mean"] for t in stuck]
        gain = max(t[OPTIMUM_ID]["speed"]["mean"] for t in stuck)
        out.append(
            [
                "one leg stuck (front, centre or rear)",
                "-",
                f"the best learners keep {min(best):.2f}-{max(best):.2f} of the optimal return "
                f"({learner_name(fastest)} walks {min(speeds):.1f}-{max(speeds):.1f} of "
                f"{gain:.1f} clicks/step)",
            ]
        )
    return out


def body_table(results: dict) -> str:
    """The MuJoCo body's findings: the physics experiment's claims."""
    physics = results["physics"]
    how = (
        "with its defaults the body draws no random number, so each controller's score is one walk"
        if physics["deterministic"]
        else f"each controller's score is the mean of {physics['rollouts']} seeded walks"
    )
    intro = wrap(f"On its MuJoCo body (the same run, the report's physics section; {how}):")
    return f"{intro}\n{rows('here', physics_report.claims(physics))}"


def _mean(line: dict, scored: str) -> float:
    return line[scored]["return_ratio"]["mean"]


def body_findings(results: dict) -> str:
    """The body against the model, in words: what the tables keep, the rankings, the falls."""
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
    """The sensitivity study in a sentence: its levels, the best speed, the seeds that walk."""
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


def wrap(text: str, width: int = 100) -> str:
    """``text`` as lines of at most ``width`` characters (words kept whole), ending in a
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
    "agreement": agreement_findings,
}
"""Each generated block of the README, by the name its markers carry."""


def check_results(results: dict) -> None:
    """Raise ValueError unless ``results`` is a reproduction's results.json of this format."""
    if results.get("format") != FORMAT or results.get("version") != FORMAT_VERSION:
        raise ValueError(
            f"--results: expected a {FORMAT} file of version {FORMAT_VERSION}, got format "
            f"{results.get('format')!r} version {results.get('version')!r}"
        )
    missing = [name for name in ("figure3", "figure5", "baselines", "sensitivity", "damage",
                                 "physics") if name not in results]  # fmt: skip
    if missing:
        raise ValueError(f"--results: no {', '.join(missing)} in it (a reproduction without them)")


def rewrite(readme: str, results: dict) -> str:
    """``readme`` with every generated block made again from ``results``.

    Raises:
        ValueError: ``results`` is not a reproduction's, a block's name is unknown, or a block of
            :data:`BLOCKS` has no markers in ``readme``.
    """
    check_results(results)
    found = {match["name"] for match in MARKER.finditer(readme)}
    unknown, absent = found - BLOCKS.keys(), BLOCKS.keys() - found
    if unknown or absent:
        raise ValueError(
            f"README: generated blocks {sorted(found)}, expected {sorted(BLOCKS)} (markers "
            "'<!-- reproduction: NAME -->' ... '<!-- /reproduction: NAME -->')"
        )
    return MARKER.sub(lambda m: f"{m.group(1)}{BLOCKS[m['name']](results)}{m.group(4)}", readme)
