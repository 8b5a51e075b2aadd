"""A training protocol whose greedy controller keeps walking when actions fail.

Under action failures (Kafka with ``p_fail`` 0.1: each leg's action fails, the leg staying, with
probability 0.1) the tabular learners trained as the paper trains (3000 steps, every episode
from BCBCBC) stand still for most of the long run: a failed step takes the robot off the few
trajectories those episodes follow, into joint states where the greedy controller keeps every
leg where it is (a *trap*: a leg that stays cannot fail, so nothing moves the robot on again).
This experiment measures that reason (the traps of each greedy controller, and how many of them
the training ever visited) and a protocol that removes it: hysteretic Q-learning (the best of
the baselines under failures) with random starts during learning (``reset_options={"init":
"random"}`` of ``learn()`` and :func:`agents.batched.learn_seeds`: every episode starts from a
joint state drawn uniformly) and a budget of 100000 steps. The two changes are also measured
apart, so that the table shows what each one does.

Every run is scored exactly against the DP optimum with action failures
(:mod:`benchmarks.reproduce.scoring`): ``speed_ratio`` is the long-run reward per step (falls
penalised) over the optimum's.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from agents.batched import learn_seeds
from agents.controller import LookupTableController
from agents.registry import LEARNERS
from benchmarks.files import write_csv, write_text
from benchmarks.reproduce import scoring
from benchmarks.reproduce.experiment import Claim, Context, Section
from benchmarks.reproduce.jobs import Job
from benchmarks.reproduce.kafka import LEARNER_OPTIONS, START, STEPS
from benchmarks.reproduce.kafka_run import ZoneRecorder
from benchmarks.reproduce.markdown import table
from benchmarks.sweep import plots
from benchmarks.sweep.aggregate import mean_interval
from benchmarks.sweep.runner import run_seeds
from hexapod_envs import kafka_v0
from hexapod_envs.model import HexapodModel

ID = "noise"
TITLE = "Under action failures: a training protocol that keeps walking"
NEEDS: tuple[str, ...] = ()
OPT_IN = False
FILES = {"table": "noise.csv", "markdown": "noise.md", "figure": "noise.png"}
P_FAIL = 0.1
LEARNER = "hysteretic_q"
TARGET = 0.8
"""The protocol is to hold this fraction of the optimum's long-run reward per step."""
CONFIDENCE = 0.95
RANDOM_STARTS = {"init": "random"}
"""The reset options of the protocol's training episodes: a uniformly drawn joint state."""


@dataclass(frozen=True)
class Budget:
    """What the experiment spends."""

    seeds: int
    """Seeds per training protocol."""
    paper_steps: int
    """Training steps of the paper's protocol (its 3000 but in smoke tests)."""
    long_steps: int
    """Training steps of the long protocols (the new protocol's budget; the quick budget's is
    too short for it to hold, and only shows the way)."""
    long_run_steps: int
    """Steps over which a controller's long-run speed is measured."""


BUDGETS = {
    "full": Budget(seeds=10, paper_steps=STEPS, long_steps=100_000, long_run_steps=1000),
    "quick": Budget(seeds=2, paper_steps=STEPS, long_steps=30_000, long_run_steps=300),
    "smoke": Budget(seeds=2, paper_steps=200, long_steps=400, long_run_steps=50),
}


@dataclass(frozen=True)
class Protocol:
    """How the learner is trained: where every episode starts, and for how many steps."""

    name: str
    random_starts: bool
    """Every episode from a uniformly drawn joint state (else from BCBCBC)."""
    long: bool
    """The long budget (``Budget.long_steps``), else the paper's."""

    @property
    def reset_options(self) -> dict[str, str] | None:
        return RANDOM_STARTS if self.random_starts else None

    def steps(self, budget: Budget) -> int:
        return budget.long_steps if self.long else budget.paper_steps


PROTOCOLS = (
    Protocol("the paper's: from BCBCBC, the paper's budget", random_starts=False, long=False),
    Protocol("random starts, the paper's budget", random_starts=True, long=False),
    Protocol("from BCBCBC, the long budget", random_starts=False, long=True),
    Protocol("random starts, the long budget (the protocol)", random_starts=True, long=True),
)
"""Today's protocol, each change alone, and both (the last: the protocol proposed)."""


def noisy_env():
    """Kafka with every action failing with probability :data:`P_FAIL`."""
    return kafka_v0.parallel_env(p_fail=P_FAIL)


def traps(model: HexapodModel, controllers: Sequence[LookupTableController]) -> np.ndarray:
    """Return ``[N, S]`` bool: the joint states where each controller keeps every leg in its zone
    (its action is the zone's stay action). Such a state is absorbing whether actions fail or not.
    """
    joint = scoring.policies(model, controllers)  # [N, S]
    zones = model.decode_state(np.arange(model.n_states))  # [S, L]
    return (model.decode_action(joint) == model.stay_action[zones]).all(axis=-1)


def visits(model: HexapodModel, recorder: ZoneRecorder) -> np.ndarray:
    """Return ``[S]``: how many steps a recorded training run acted in each joint state."""
    states = model.encode_state(np.array(recorder.zones, dtype=np.int64).reshape(-1, model.n_legs))
    return np.bincount(states, minlength=model.n_states)


def train(
    protocol: dict[str, Any], budget: dict[str, int], seeds: Sequence[int]
) -> list[dict[str, Any]]:
    """Return the protocol (a :class:`Protocol` as a dict) for every run seed: each seed's exact
    scores, its controller's traps, and, for the paper's budget, the joint states its training
    visited.

    The paper's budget learns each seed alone with a :class:`ZoneRecorder` (the same learners
    as :func:`~agents.batched.learn_seeds`, bit for bit); the long one learns them in one batch.
    """
    protocol, budget = Protocol(**protocol), Budget(**budget)
    env = noisy_env()
    learner_seeds = [run_seeds(s)[0] for s in seeds]
    steps = protocol.steps(budget)
    recorders: list[ZoneRecorder | None] = [None] * len(seeds)
    if protocol.long:
        learners = learn_seeds(
            LEARNER,
            env,
            learner_seeds,
            steps=steps,
            reset_options=protocol.reset_options,
            **LEARNER_OPTIONS,
        )
    else:
        learners, recorders = [], [ZoneRecorder() for _ in seeds]
        for seed, recorder in zip(learner_seeds, recorders, strict=True):
            learner = LEARNERS[LEARNER](env, seed=seed, **LEARNER_OPTIONS)
            learner.learn(
                env, steps=steps, reset_options=protocol.reset_options, callbacks=[recorder]
            )
            learners.append(learner)
    controllers = [learner.greedy_controller() for learner in learners]
    model = env.model
    metrics = scoring.score(model, controllers, int(env.max_cycles), budget.long_run_steps)
    trapped = traps(model, controllers)
    out = []
    for row, stuck, recorder in zip(metrics, trapped, recorders, strict=True):
        row = {**row, "steps": steps, "traps": int(stuck.sum()), "joint_states": model.n_states}
        if recorder is not None:
            counts = visits(model, recorder)
            row["visited_states"] = int(np.count_nonzero(counts))
            row["unvisited_traps"] = int(np.count_nonzero(stuck & (counts == 0)))
            row["trap_visits"] = int(counts[stuck].sum())
        out.append(row)
    return out


def cost(protocol: Protocol, budget: Budget) -> float:
    """Return a protocol's seconds on one core, as measured: a batched step costs about 6e-5 s and
    1.5e-6 s more per seed, a step learned one seed at a time with a recorder 8e-5 s."""
    steps = protocol.steps(budget)
    if protocol.long:
        return steps * (6e-5 + 1.5e-6 * budget.seeds) + 0.2
    return steps * budget.seeds * 8e-5 + 0.2


def jobs(context: Context) -> list[Job]:
    """Return a job per protocol, over the same seeds."""
    budget = context.budget
    seeds = list(range(context.seed, context.seed + budget.seeds))
    return [
        Job(
            f"hysteretic Q under p_fail {P_FAIL}: {protocol.name}",
            "benchmarks.reproduce.experiments.noise:train",
            (vars(protocol), vars(budget), seeds),
            cost(protocol, budget),
        )
        for protocol in PROTOCOLS
    ]


def summarise(results: Sequence[list[dict]], seed: int) -> list[dict[str, Any]]:
    """Return a row per protocol, in order: mean and interval of the ratio to the optimum, the seeds
    at the target, speed, falls, time standing still, traps and (where recorded) visits."""
    rng = np.random.default_rng(seed)
    rows = []
    for protocol, runs in zip(PROTOCOLS, results, strict=True):
        ratio = np.array([run["speed_ratio"] for run in runs])
        mean, low, high = mean_interval(ratio, rng, CONFIDENCE)
        row = {
            "protocol": protocol.name,
            "random_starts": protocol.random_starts,
            "steps": runs[0]["steps"],
            "seeds": len(runs),
            "ratio_mean": float(mean),
            "ratio_low": float(low),
            "ratio_high": float(high),
            "ratio_min": float(ratio.min()),
            "seeds_at_target": int(np.sum(ratio >= TARGET - 1e-9)),
            "speed_mean": float(np.mean([run["speed"] for run in runs])),
            "fall_rate_mean": float(np.mean([run["fall_rate"] for run in runs])),
            "standstill_mean": float(np.mean([run["standstill"] for run in runs])),
            "return_ratio_mean": float(np.mean([run["return_ratio"] for run in runs])),
            "traps_mean": float(np.mean([run["traps"] for run in runs])),
            "optimal_gain": runs[0]["optimal_gain"],
            "joint_states": runs[0]["joint_states"],
        }
        if "visited_states" in runs[0]:
            row["visited_states_mean"] = float(np.mean([run["visited_states"] for run in runs]))
            traps_total = max(1, sum(run["traps"] for run in runs))
            row["unvisited_trap_fraction"] = float(
                sum(run["unvisited_traps"] for run in runs) / traps_total
            )
            visited_traps = traps_total - sum(run["unvisited_traps"] for run in runs)
            row["visits_per_visited_trap"] = float(
                sum(run["trap_visits"] for run in runs) / max(1, visited_traps)
            )
        rows.append(row)
    return rows


def figure(results: Sequence[list[dict]], rows: Sequence[dict[str, Any]]):
    """Per protocol, every seed's ratio to the optimum (left) and time standing still (right)."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(12.0, 4.2), layout="constrained")
    left, right = fig.subplots(1, 2)
    y = np.arange(len(rows))[::-1]
    for at, runs, row in zip(y, results, rows, strict=True):
        jitter = np.linspace(-0.15, 0.15, len(runs))
        left.plot([r["speed_ratio"] for r in runs], at + jitter, "o", ms=4, alpha=0.7)
        spread = [[row["ratio_mean"] - row["ratio_low"]], [row["ratio_high"] - row["ratio_mean"]]]
        left.errorbar([row["ratio_mean"]], [at], xerr=spread, fmt="|k", ms=14, capsize=4)
        right.plot([r["standstill"] for r in runs], at + jitter, "o", ms=4, alpha=0.7)
    labels = [f"{row['protocol']}\n({row['steps']} steps)" for row in rows]
    left.set_yticks(y, labels, fontsize=8)
    right.set_yticks(y, [""] * len(rows))
    left.axvline(1.0, **plots.OPTIMUM_STYLE, label="DP optimum")
    left.axvline(TARGET, color="tab:red", linestyle=":", label=f"{TARGET:g} of it")
    left.set_xlabel("long-run reward per step / DP optimum (falls penalised)")
    right.set_xlabel("fraction of the long run standing still")
    left.legend(fontsize=8, loc="lower left")
    return plots.titled(
        fig,
        f"Hysteretic Q-learning on Kafka with p_fail {P_FAIL}: per seed, mean and "
        f"{100 * CONFIDENCE:g}% interval",
    )


def markdown_table(rows: Sequence[dict[str, Any]]) -> str:
    header = ["training protocol", "steps", "seeds", "reward per step / optimum", "worst seed",
              f"seeds ≥ {TARGET:g}", "speed (clicks/step)", "falls per step",
              "long run standing still", "traps per controller",
              "joint states visited in training", "traps never visited"]  # fmt: skip
    cells = [
        [
            row["protocol"],
            row["steps"],
            row["seeds"],
            f"{row['ratio_mean']:.3f} [{row['ratio_low']:.3f}, {row['ratio_high']:.3f}]",
            f"{row['ratio_min']:.3f}",
            f"{row['seeds_at_target']}/{row['seeds']}",
            f"{row['speed_mean']:.2f}",
            f"{row['fall_rate_mean']:.3f}",
            f"{row['standstill_mean']:.2f}",
            f"{row['traps_mean']:.1f}",
            f"{row['visited_states_mean']:.0f}" if "visited_states_mean" in row else "-",
            f"{row['unvisited_trap_fraction']:.2f}" if "visited_states_mean" in row else "-",
        ]
        for row in rows
    ]
    return table(header, cells, align="lrrlrrrrrrrr")


def finish(results: list, context: Context, finished: dict[str, Section]) -> Section:
    """Return the table (CSV per seed, Markdown per protocol), the figure and the section."""
    rows = summarise(results, context.seed)
    out = context.out
    header = ["protocol", "seed", *scoring.METRICS, "traps"]
    cells = [
        [protocol.name, context.seed + i, *(run[m] for m in scoring.METRICS), run["traps"]]
        for protocol, runs in zip(PROTOCOLS, results, strict=True)
        for i, run in enumerate(runs)
    ]
    write_csv(out / FILES["table"], header, cells)
    text = markdown_table(rows)
    write_text(out / FILES["markdown"], text)
    plots.save_png(figure(results, rows), out / FILES["figure"])
    today, starts_only, long_only, proposed = rows
    holds = proposed["ratio_mean"] >= TARGET - 1e-9
    markdown = (
        f"Kafka with every action failing with probability {P_FAIL} (the leg stays), hysteretic "
        f"Q-learning (mirrored legs sharing a table, its default rates), {today['seeds']} seeds "
        "per training protocol, scored exactly against the DP optimum with failures "
        f"({today['optimal_gain']:.3g} clicks/step): the long-run reward per step over "
        f"{context.budget.long_run_steps} steps as a fraction of it. (`{FILES['table']}` has "
        "every seed.)\n\n"
        f"Why today's controllers stand still: trained as the paper trains (every episode from "
        f"{START}, {today['steps']} steps), a seed's training acts in "
        f"{today['visited_states_mean']:.0f} of the {today['joint_states']} joint states, "
        f"{today['steps'] / today['visited_states_mean']:.1f} steps in each on average. Its "
        f"greedy controller keeps every leg where it is in {today['traps_mean']:.1f} joint states "
        "(traps: a leg that stays cannot fail, so the robot stays there for good); "
        f"{100 * today['unvisited_trap_fraction']:.0f}% of the traps were never visited in "
        f"training, the others {today['visits_per_visited_trap']:.1f} steps each on average. "
        "A failed step takes the robot off the trajectories from BCBCBC into them: the long "
        f"run stands still {100 * today['standstill_mean']:.0f}% of the time, while the "
        f"10-step return from BCBCBC keeps {today['return_ratio_mean']:.2f} of the optimum's.\n\n"
        + text
        + "\n"
        + (
            f"**Random starts with the long budget hold {proposed['ratio_mean']:.3f} of the "
            f"optimum** (worst seed {proposed['ratio_min']:.3f}, "
            f"{proposed['seeds_at_target']}/{proposed['seeds']} seeds at {TARGET:g} or more), "
            f"against {today['ratio_mean']:.3f} for the paper's protocol "
            f"({proposed['speed_mean']:.2f} against {today['speed_mean']:.2f} clicks/step)."
            if holds
            else f"**No protocol here holds {TARGET:g} of the optimum**: the best mean is "
            f"{max(row['ratio_mean'] for row in rows):.3f}."
        )
        + f" Each change alone is not enough: random starts in the paper's budget act in "
        f"{starts_only['visited_states_mean']:.0f} joint states, but "
        f"{starts_only['steps'] / starts_only['visited_states_mean']:.1f} steps in each leave "
        f"{starts_only['traps_mean']:.1f} traps per controller (standing still "
        f"{100 * starts_only['standstill_mean']:.0f}% of the long run); the long budget from "
        f"{START} leaves {long_only['traps_mean']:.1f} (standing still "
        f"{100 * long_only['standstill_mean']:.0f}% of the long run); both leave "
        f"{proposed['traps_mean']:.1f}.\n\n"
        f"![training protocols under action failures]({FILES['figure']})\n"
    )
    claim = Claim(
        f"long-run reward per step under p_fail {P_FAIL}, of the DP optimum (hysteretic Q, "
        "random starts, long budget)",
        "-",
        f"{proposed['ratio_mean']:.3f} (the paper's protocol: {today['ratio_mean']:.3f})",
    )
    return Section(
        ID,
        TITLE,
        markdown,
        {"protocols": rows, "holds_target": bool(holds), "target": TARGET},
        list(FILES.values()),
        [claim],
    )
