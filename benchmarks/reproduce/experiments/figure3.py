"""Figure 3 and past it: φ_tripod, the GA's tripod controller on Cruse, then six unshared tables.

Measures how many of Cruse's 4096 joint states φ_tripod (the GA's best shared-table controller,
:mod:`benchmarks.reproduce.figure3`) reaches the tripod from, against the paper's 98.4% and the
symmetry bound; then how far a local search over six unshared tables goes past that bound
(:mod:`benchmarks.reproduce.beyond`). One job does both (the search starts from the GA's
controller). Writes ``figure3_*`` and ``beyond_*``; results: Figure 3's numbers, with the search's
under ``beyond``. The physics experiment walks φ_tripod from ``figure3_controller.json``.
"""

from __future__ import annotations

from dataclasses import dataclass

from benchmarks.reproduce.experiment import Claim, Context, Section, without
from benchmarks.reproduce.figure3 import PAPER_REACH
from benchmarks.reproduce.jobs import Job
from benchmarks.reproduce.markdown import block, percent, table

ID = "figure3"
TITLE = "Figure 3: φ_tripod, the GA's tripod controller (Cruse: 4 zones, sparse coupling)"
NEEDS = ()
OPT_IN = False
TEXTS = ("gait", "cycle", "attractors")
"""The job's texts for the report (not numbers for results.json)."""
QUOTES = {
    "reach": "The best solution we found in this way was labelled φ_tripod which got to a tripod "
    "gait from 98.4% of all possible initial conditions.",
    "portrait": "Beginning from any node on the attractor basin portrait, and following the "
    "transitions inward (one per time-step), one will always wind up on the inner hexagon "
    "(tripod gait).",
}


@dataclass(frozen=True)
class Budget:
    """What Figure 3 spends."""

    generations: int
    """The GA's generation cap on Cruse (it stops earlier at the symmetry bound)."""
    sweeps: int
    """At most this many sweeps of the local search past the bound (it stops at 4096/4096)."""


BUDGETS = {
    "full": Budget(generations=300, sweeps=20),
    "quick": Budget(generations=20, sweeps=2),
    "smoke": Budget(generations=4, sweeps=2),
}


def jobs(context: Context) -> list[Job]:
    """Return one job: the GA, then the local search (the GA stops at the bound, about 70
    generations)."""
    budget = context.budget
    cost = 0.1 * min(budget.generations, 70) + 0.6 * budget.sweeps + 2.0
    arguments = (context.seed, budget.generations, budget.sweeps, str(context.out))
    label = "the GA on Cruse, then unshared tables"
    return [Job(label, "benchmarks.reproduce.figure3:job", arguments, cost)]


def finish(results: list, context: Context, finished: dict[str, Section]) -> Section:
    """Figure 3's section, then the one past the bound; the claim of the reach."""
    (found,) = results
    fig3, beyond = found["figure3"], found["beyond"]
    claim = Claim(
        "φ_tripod reaches the tripod from",
        f"{percent(PAPER_REACH)} of the initial conditions",
        f"{percent(fig3['reach_fraction'])} ({fig3['reach_states']}/{fig3['joint_states']}; "
        f"symmetry bound {percent(fig3['symmetry_bound'])}); with six unshared tables "
        f"{beyond['reach_states']}/{beyond['joint_states']}",
    )
    return Section(
        ID,
        TITLE,
        f"{figure3_markdown(fig3)}\n{beyond_markdown(beyond, fig3)}",
        {**without(fig3, TEXTS), "beyond": without(beyond, TEXTS)},
        found["files"],
        [claim],
    )


def figure3_markdown(data: dict) -> str:
    """Return the body of Figure 3's section: ours beside the paper's, the gait diagram, the
    attractors."""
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
    return f"""{beside}
{verdict}

Our gait diagram, from the random initial condition {data["initial_condition"]} (a column per
step, the leftmost the initial condition; `X` marks a step into a fall):

{gait}
The paper says "{QUOTES["portrait"]}" That holds for the nodes its portrait draws, the tripod's
basin. Over all joint states our φ_tripod has these attractors:

{block(data["attractors"])}"""


def beyond_markdown(data: dict, fig3: dict) -> str:
    """Return the section past the bound, heading included: the search, its changes, its gait."""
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
