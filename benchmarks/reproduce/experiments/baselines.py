"""The baselines: the paper's Kafka experiment for every learner that learns per step.

Measures every per-step learner (the tabular Q-learners and the DQN baselines,
:mod:`benchmarks.reproduce.baselines`) over many seeds, scored exactly: the greedy 10-step return
from BCBCBC over the DP optimum and the long-run speed, beside random lookup tables and the
optimum. Writes ``baselines*``; results: per learner (and ``dp_optimum``, ``random_tables``) its
seeds, steps, seeds at the optimum and each metric's mean and interval. Figure 5's section
and the damage experiment read its rows (``data["rows"]``) and runs (``data["runs"]``).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from benchmarks.reproduce import baselines
from benchmarks.reproduce.baselines import DQN_OPTIONS, OPTIMUM, RANDOM, Row
from benchmarks.reproduce.experiment import Claim, Context, Section
from benchmarks.reproduce.jobs import Job
from benchmarks.reproduce.kafka import STEPS
from benchmarks.reproduce.kafka_run import LEARNER
from benchmarks.reproduce.markdown import percent
from benchmarks.sweep.plots import learner_name

ID = "baselines"
TITLE = "Baselines: the same experiment for every per-step learner"
NEEDS = ()
OPT_IN = False


@dataclass(frozen=True)
class Budget:
    """What the baselines spend."""

    steps: int
    """Training steps of every tabular learner (the paper's 3000 but in smoke tests)."""
    seeds: int
    """Seeds per tabular learner (``--n-seeds`` overrides it)."""
    dqn_seeds: int
    """At most this many seeds for each DQN baseline."""
    dqn_steps: int
    """Training steps of each DQN baseline (the paper's 3000 in a full run)."""
    long_run_steps: int
    """Steps over which a controller's long-run speed is measured."""


BUDGETS = {
    "full": Budget(steps=STEPS, seeds=20, dqn_seeds=10, dqn_steps=STEPS, long_run_steps=1000),
    "quick": Budget(steps=STEPS, seeds=5, dqn_seeds=1, dqn_steps=500, long_run_steps=300),
    "smoke": Budget(steps=200, seeds=2, dqn_seeds=1, dqn_steps=200, long_run_steps=50),
}


def seeds(context: Context) -> int:
    """Seeds per tabular learner in the baselines of this reproduction (``--n-seeds``, else the
    budget's), whichever experiment's ``context`` it is."""
    return context.seeds or BUDGETS[context.effort].seeds


def jobs(context: Context) -> list[Job]:
    """Return the runs' jobs (:func:`benchmarks.reproduce.baselines.jobs`)."""
    runs = baselines.specs(context.budget, context.seed, seeds(context), extra=context.learners)
    return baselines.jobs(runs)


def finish(results: list, context: Context, finished: dict[str, Section]) -> Section:
    """Return the tables and figures; the claim of cooperative Q-learning over seeds."""
    runs = [row for result in results for row in result]
    random = baselines.random_rows(context.seed, seeds(context), context.budget.long_run_steps)
    written = baselines.write(runs, random, context.seed, context.out)
    rows = written["rows"]
    coop = next((r for r in rows if r.learner == LEARNER), None)
    claims = []
    if coop is not None:
        mean, low, high = coop.summary["return_ratio"]
        claims.append(
            Claim(
                f"cooperative Q-learning over {coop.seeds} seeds (greedy return / optimum)",
                "one typical run",
                f"{mean:.3g} [{low:.3g}, {high:.3g}]",
            )
        )
    return Section(
        ID,
        TITLE,
        markdown(rows, context, written["commands"]),
        baselines.headline(rows),
        written["files"],
        claims,
        {"rows": rows, "runs": runs},
    )


def dqn_settings(context: Context) -> str:
    """What the DQN baselines were given, in a sentence."""
    options = ", ".join(f"{k}={v}" for k, v in DQN_OPTIONS.items())
    budget = context.budget
    return (
        f" The DQN baselines (Stable-Baselines3's DQN) get {min(seeds(context), budget.dqn_seeds)} "
        f"seed(s) of {budget.dqn_steps} robot steps with {options}; their other hyperparameters "
        "are the defaults of agents.dqn (the README says why these)."
    )


def markdown(rows: Sequence[Row], context: Context, commands: str) -> str:
    """Return the section's body: the experiment, the table, the ranking, the sweep ``commands``
    that make its runs (:func:`benchmarks.reproduce.baselines.commands_markdown`), the figures."""
    learned = sorted(
        (r for r in rows if r.learner not in (OPTIMUM, RANDOM)),
        key=lambda r: -r.summary["return_ratio"][0],
    )
    ranking = ", ".join(
        f"{learner_name(r.learner)} {r.summary['return_ratio'][0]:.3g}" for r in learned
    )
    random = next(r for r in rows if r.learner == RANDOM)
    dqn = dqn_settings(context) if any(baselines.is_dqn(r.learner) for r in learned) else ""
    budget = context.budget
    return f"""\
Every learner that learns per step gets the Figure 5 experiment (Kafka, 10-step episodes from
BCBCBC, the paper's linear p_explore, {budget.steps} steps), over {seeds(context)} seeds
from {context.seed}. Scored exactly: the greedy controller's 10-step return from BCBCBC as a
fraction of the DP optimum (60 clicks), and its speed over a {budget.long_run_steps}-step run.
The paper has no such table; it ran one learner once.{dqn}

{baselines.markdown(rows)}
By mean return ratio: {ranking}. Random lookup tables (one per seed) fall on
{percent(random.summary["fall_rate"][0])} of their steps.

{commands}
![learning curves of every learner, with the DP optimum](baselines_curves.png)

![scores of every learner over its seeds](baselines_scores.png)
"""
