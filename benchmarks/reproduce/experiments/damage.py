"""Noise and damage: the baselines' tabular learners and the GA on damaged variants of Kafka.

Measures every tabular learner and the GA (speed fitness) with every action failing with
probability 0.1, and with one leg stuck for each leg role (:mod:`benchmarks.reproduce.damage`),
each scored exactly against the variant's own DP optimum, beside the baselines' undamaged runs.
Writes ``damage.md`` and ``damage.png``; results: per variant (``no_damage``, ``p_fail_0.1``,
``front_leg_stuck``...) its optimum and each learner's scores. Needs the baselines (their
tabular runs are the undamaged robot).
"""

from __future__ import annotations

from dataclasses import dataclass

from agents.registry import TABULAR_LEARNERS
from benchmarks.reproduce import damage
from benchmarks.reproduce.baselines import OPTIMUM, RANDOM, Row, headline
from benchmarks.reproduce.experiment import Claim, Context, Section
from benchmarks.reproduce.jobs import Job
from benchmarks.reproduce.kafka import STEPS
from benchmarks.sweep.plots import learner_name

ID = "damage"
TITLE = "The learners under noise and damage"
NEEDS = ("baselines",)
OPT_IN = False
NOISY = "p_fail 0.1"
"""The variant whose numbers the claims table shows."""


@dataclass(frozen=True)
class Budget:
    """What the damaged variants spend."""

    seeds: int
    """Seeds per tabular learner and variant (the GA gets a fifth of them)."""
    steps: int
    """Training steps of every tabular learner (the paper's 3000 but in smoke tests)."""
    generations: int
    """Generations of the GA (speed fitness) per variant."""
    long_run_steps: int
    """Steps over which a controller's long-run speed is measured."""


BUDGETS = {
    "full": Budget(seeds=10, steps=STEPS, generations=120, long_run_steps=1000),
    "quick": Budget(seeds=1, steps=STEPS, generations=5, long_run_steps=300),
    "smoke": Budget(seeds=2, steps=200, generations=2, long_run_steps=50),
}


def jobs(context: Context) -> list[Job]:
    """Return the runs' jobs (:func:`benchmarks.reproduce.damage.jobs`)."""
    return damage.jobs(context.budget, context.seed)


def finish(results: list, context: Context, finished: dict[str, Section]) -> Section:
    """Return the table and figure beside the baselines' undamaged runs; the claim under noise."""
    rows = [row for result in results for row in result]
    runs = finished["baselines"].data["runs"]
    clean = [r for r in runs if r["spec"]["algo"] in TABULAR_LEARNERS]
    written = damage.write(rows, clean, context.seed, context.out)
    tables, optima = written["tables"], written["optima"]
    claims = []
    noisy = tables.get(NOISY)
    if noisy:
        learned = [r for r in noisy if r.learner not in (OPTIMUM, RANDOM, "ga")]
        claims.append(
            Claim(
                "the tabular learners with 10% of the actions failing",
                "-",
                f"10-step return up to {max(r.summary['return_ratio'][0] for r in learned):.2f} "
                f"of the optimum, long-run speed up to "
                f"{max(r.summary['speed'][0] for r in learned):.2f} of "
                f"{optima[NOISY][1]:.2f} clicks/step",
            )
        )
    results_json = {
        damage.variant_id(variant): {"optimum": list(optima[variant]), **headline(members)}
        for variant, members in tables.items()
    }
    return Section(ID, TITLE, markdown(written), results_json, written["files"], claims)


def divergence(tables: dict[str, list[Row]], optima: dict[str, tuple]) -> str:
    """What the 10-step return and the long run say under action failures, in numbers."""
    noisy = tables.get(NOISY)
    if not noisy:
        return ""
    learners = [r for r in noisy if r.learner not in (OPTIMUM, RANDOM, "ga")]
    best = max(learners, key=lambda r: r.summary["return_ratio"][0])
    gain = optima[NOISY][1]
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


def markdown(written: dict) -> str:
    """Return the section's body: the variants, the table, the figure, where the two scores part."""
    return f"""\
The baselines again on four variants of Kafka: every action failing with probability 0.1 (the leg
stays), and one leg stuck (it keeps its zone from BCBCBC and ignores its actions) for each leg
role. Every tabular learner, and the GA with the speed fitness (the mean long-run clicks per step
over all starts, falls penalised; with a leg stuck it refuses the tripod as a target, which no
controller can walk), mirrored legs sharing tables as in the baselines, each scored exactly
against the variant's own DP optimum (the expected values under action failures). The tabular
learners learn batched over seeds, action failures included (agents.batched: one random generator
per robot, so each seed's run is the one it would be alone).

{written["markdown"]}
![scores under noise and damage](damage.png)

{divergence(written["tables"], written["optima"])}
"""
