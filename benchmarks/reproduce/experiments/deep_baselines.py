"""Deep baselines on Kafka: how many env steps a deep learner needs for 0.9 of the optimum.

The paper learns Kafka's gait in 3000 steps with one lookup table per leg. Here the deep
learners learn the same task (Kafka, 10-step episodes from ``BCBCBC``):

- shared and central PPO (``shared_ppo``, ``central_ppo`` of :mod:`agents.ppo`, one torch
  thread): every ``every`` env steps their greedy lookup table
  (:meth:`agents.deep.DeepLearner.greedy_controller`) is scored exactly
  (:func:`benchmarks.reproduce.scoring.score`);
- BenchMARL's VDN and MAPPO (:mod:`hexapod_envs.benchmarl`, with the ``[marl]`` extra): after
  every batch of frames (a frame is one robot's env step) their deterministic policy walks one
  episode from ``BCBCBC`` on 16 robots; Kafka has no action failures, so that return is exact;
- the tabular learners, for comparison: a run per budget of :data:`TABULAR_BUDGETS`-like steps
  (:func:`agents.batched.learn_seeds`, the paper's linear ``p_explore`` over each run), its
  greedy table scored exactly.

A learner's steps to 0.9 in a seed: the first evaluation (the smallest budget, for a tabular
learner) whose greedy return is >= 0.9 of the DP optimum (60 clicks); the row's figure is the
median over seeds (a seed that never reaches it counts as infinitely slow). Writes
``deep_baselines.md``, ``deep_baselines.csv`` and ``deep_baselines_curves.png``.
"""

from __future__ import annotations

import contextlib
import importlib.util
import io
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from benchmarks.reproduce.experiment import Claim, Context, Section
from benchmarks.reproduce.jobs import Job
from benchmarks.reproduce.kafka import STEPS

ID = "deep_baselines"
TITLE = "Deep baselines: env steps to 0.9 of the optimum on Kafka"
NEEDS: tuple[str, ...] = ()
OPT_IN = True
FILES = {
    "table": "deep_baselines.md",
    "csv": "deep_baselines.csv",
    "figure": "deep_baselines_curves.png",
}
SHARE = 0.9
"""The fraction of the optimum a learner has to reach."""
DEEP = ("shared_ppo", "central_ppo")
MARL = ("vdn", "mappo")
TABULAR = ("cooperative_q", "hysteretic_q")
MARL_ABSENT = "BenchMARL is not installed (the [marl] extra): not run"


@dataclass(frozen=True)
class Budget:
    """What the experiment spends."""

    seeds: int
    """Seeds per deep learner (``--n-seeds`` overrides it)."""
    shared_ppo_steps: int
    """Env steps of each shared-PPO run (its cap)."""
    central_ppo_steps: int
    """Env steps of each central-PPO run (its cap)."""
    marl_frames: int
    """Frames (robot env steps) of each VDN and MAPPO run (their cap)."""
    marl_batch: int
    """Frames per BenchMARL batch: its policy is evaluated after every batch."""
    every: int
    """Env steps between two evaluations of a PPO's greedy table."""
    tabular_seeds: int
    """Seeds per tabular learner and budget."""
    tabular_budgets: tuple[int, ...]
    """The budgets (env steps) the tabular learners run at, one run per budget."""


BUDGETS = {
    "full": Budget(3, 20_000, 50_000, 100_000, 1000, 500, 10, (250, 500, 1000, 2000, STEPS)),
    "quick": Budget(1, 20_000, 10_000, 20_000, 1000, 500, 5, (250, 500, 1000, 2000, STEPS)),
    "smoke": Budget(1, 200, 200, 200, 100, 100, 2, (50, 200)),
}
"""The full caps: shared PPO 20000 steps (where it reached the optimum in 3 of 3 seeds), central
PPO 50000 (it had not at 20000), VDN and MAPPO 100000 frames (where both had). Two quick runs
measured 10-14, 3, 16-21 and 12-15 CPU seconds for shared PPO at 20000, central PPO at 10000, VDN
and MAPPO at 20000: the full stage is some 500-650 CPU seconds, 5 minutes or so on 2 idle
cores."""


def marl_installed() -> bool:
    """Whether BenchMARL can be imported (the ``[marl]`` extra)."""
    return importlib.util.find_spec("benchmarl") is not None


def _kafka():
    from hexapod_envs import kafka_v0

    return kafka_v0.parallel_env()


def ratios(controllers: list) -> list[float]:
    """Return the exact greedy return over the optimum of each Kafka lookup-table controller."""
    from benchmarks.reproduce import scoring

    env = _kafka()
    scores = scoring.score(env.model, controllers, int(env.max_cycles), int(env.max_cycles))
    return [s["return_ratio"] for s in scores]


def learn_deep(name: str, seed: int, steps: int, every: int) -> dict:
    """Return one PPO run on Kafka for ``steps`` env steps: its greedy table's exact return ratio
    every ``every`` steps and at the end (``{"steps": [...], "ratio": [...]}``)."""
    from agents import LEARNERS
    from agents.callbacks import Callback

    curve: dict[str, list] = {"steps": [], "ratio": []}

    def evaluate(learner) -> None:
        curve["steps"].append(int(learner.num_timesteps))
        curve["ratio"].append(ratios([learner.greedy_controller()])[0])

    class Evaluation(Callback):
        def on_step(self, transition, infos) -> bool:
            if self.learner.num_timesteps >= every * (len(curve["steps"]) + 1):
                evaluate(self.learner)
            return True

    env = _kafka()
    learner = LEARNERS[name](env, seed=seed, torch_threads=1)
    learner.learn(env, steps=steps, callbacks=[Evaluation()])
    if not curve["steps"] or curve["steps"][-1] < learner.num_timesteps:
        evaluate(learner)  # the table at the cap
    return curve


def learn_marl(algorithm: str, seed: int, frames: int, batch: int) -> dict:
    """Return one BenchMARL run of ``algorithm`` on Kafka for ``frames`` frames: its deterministic
    policy's return over the optimum after every batch of ``batch`` frames."""
    import torch

    from hexapod_envs import benchmarl

    torch.set_num_threads(1)
    task = benchmarl.HexapodTask.KAFKA.get_task()
    curve = benchmarl.GreedyCurve(task)
    with tempfile.TemporaryDirectory() as folder:
        run = benchmarl.experiment(
            algorithm,
            task,
            frames,
            seed,
            folder,
            callbacks=[curve],
            on_policy_collected_frames_per_batch=batch,
            off_policy_collected_frames_per_batch=batch,
            on_policy_minibatch_size=min(batch, 400),
            off_policy_n_optimizer_steps=max(1, batch // 10),
        )
        with contextlib.redirect_stderr(io.StringIO()), contextlib.redirect_stdout(io.StringIO()):
            run.run()  # BenchMARL's own progress bar and prints, under the reproduction's bar
    best = benchmarl.optimum(task)
    return {"steps": curve.frames, "ratio": [value / best for value in curve.returns]}


def learn_tabular(name: str, seeds: list[int], steps: int) -> list[float]:
    """Return the exact greedy return ratio of ``name`` after ``steps`` env steps on Kafka (the
    paper's arguments), one run per seed in lockstep."""
    from agents.batched import learn_seeds
    from benchmarks.reproduce.kafka import hyperparameters

    learners = learn_seeds(name, "Kafka", seeds, steps=steps, **hyperparameters())
    return ratios([learner.greedy_controller() for learner in learners])


def jobs(context: Context) -> list[Job]:
    """Return one job per deep learner and seed, and per tabular learner and budget."""
    budget = context.budget
    module = __name__
    n = context.seeds or budget.seeds
    runs = []
    for name, steps in (
        ("shared_ppo", budget.shared_ppo_steps),
        ("central_ppo", budget.central_ppo_steps),
    ):
        for k in range(n):
            args = (name, context.seed + k, steps, budget.every)
            runs.append(Job(f"{name} seed {k}", f"{module}:learn_deep", args, 0.0006 * steps))
    if marl_installed():
        for name, cost in (("vdn", 0.0008), ("mappo", 0.0006)):
            for k in range(n):
                args = (name, context.seed + k, budget.marl_frames, budget.marl_batch)
                runs.append(
                    Job(f"{name} seed {k}", f"{module}:learn_marl", args, cost * args[2] + 5)
                )
    seeds = list(range(context.seed, context.seed + budget.tabular_seeds))
    for name in TABULAR:
        for steps in budget.tabular_budgets:
            runs.append(
                Job(f"{name} {steps}", f"{module}:learn_tabular", (name, seeds, steps), 0.2)
            )
    return runs


def first_at(curve: dict, share: float = SHARE) -> int | None:
    """Return the env steps of a curve's first evaluation at ``share`` of the optimum or above."""
    reached = [s for s, r in zip(curve["steps"], curve["ratio"], strict=True) if r >= share]
    return reached[0] if reached else None


def row(name: str, kind: str, per_seed: list[int | None], cap: int, final: list[float]) -> dict:
    """Return a learner's row: the median steps to 0.9 over its seeds (None with a reason)."""
    median = float(np.median([np.inf if s is None else s for s in per_seed]))
    reached = sum(s is not None for s in per_seed)
    steps = int(median) if np.isfinite(median) else None
    reason = (
        None
        if steps is not None
        else f"not reached within {cap} steps ({reached}/{len(per_seed)} seeds)"
    )
    return {
        "learner": name,
        "kind": kind,
        "seeds": len(per_seed),
        "cap": cap,
        "steps_to_0.9": steps,
        "reason": reason,
        "reached": reached,
        "per_seed": per_seed,
        "final_ratio": float(np.mean(final)) if final else None,
    }


def collect(results: list, context: Context) -> tuple[list[dict], dict[str, list[dict]]]:
    """Return the rows of every learner and the curves (mean ratio per evaluation) of the figure."""
    budget = context.budget
    labels = [job.label for job in jobs(context)]
    deep: dict[str, list[dict]] = {}
    tabular: dict[str, dict[int, list[float]]] = {}
    for label, result in zip(labels, results, strict=True):
        if " seed " in label:
            deep.setdefault(label.rsplit(" seed ", 1)[0], []).append(result)
        else:
            name, steps = label.rsplit(" ", 1)
            tabular.setdefault(name, {})[int(steps)] = result
    caps = {
        "shared_ppo": budget.shared_ppo_steps,
        "central_ppo": budget.central_ppo_steps,
        "vdn": budget.marl_frames,
        "mappo": budget.marl_frames,
    }
    seeds = range(budget.tabular_seeds)
    rows = []
    for name in TABULAR:
        by_budget = tabular[name]
        cap = max(by_budget)
        per_seed = [
            next((s for s in sorted(by_budget) if by_budget[s][k] >= SHARE), None) for k in seeds
        ]
        rows.append(row(name, "tabular (budget sweep)", per_seed, cap, by_budget[cap]))
    for name in DEEP + MARL:
        if name not in deep:
            rows.append(
                {
                    **row(name, "BenchMARL", [None], caps[name], []),
                    "seeds": 0,
                    "reason": MARL_ABSENT,
                    "per_seed": [],
                }
            )
            continue
        curves = deep[name]
        kind = "deep (agents.ppo)" if name in DEEP else "BenchMARL"
        rows.append(
            row(
                name,
                kind,
                [first_at(c) for c in curves],
                caps[name],
                [c["ratio"][-1] for c in curves if c["ratio"]],
            )
        )
    figure_curves = {
        **{
            name: [{"steps": sorted(b), "ratio": [b[s][k] for s in sorted(b)]} for k in seeds]
            for name, b in tabular.items()
        },
        **deep,
    }
    return rows, figure_curves


def figure(curves: dict[str, list[dict]]):
    """Plot the greedy return ratio (mean over seeds) against env steps, log x, each learner."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(8.0, 4.5), layout="constrained")
    axes = fig.subplots()
    for name, runs in curves.items():
        n = min(len(c["steps"]) for c in runs)
        if n == 0:
            continue
        mean = np.mean([c["ratio"][:n] for c in runs], axis=0)
        style = "o-" if name in TABULAR else "-"
        axes.plot(runs[0]["steps"][:n], mean, style, label=f"{name} ({len(runs)} seed(s))")
    axes.axhline(1.0, color="black", linestyle="--", linewidth=1)
    axes.axhline(SHARE, color="black", linestyle=":", linewidth=1)
    axes.axvline(STEPS, color="grey", linestyle=":", linewidth=1)
    axes.set_xscale("log")
    axes.set_xlabel("env steps (robot steps; dotted vertical: the paper's 3000)")
    axes.set_ylabel("greedy return / DP optimum")
    axes.set_title("Kafka: greedy return over the optimum while learning", fontsize=10)
    axes.legend(fontsize=8)
    return fig


def _steps(r: dict) -> str:
    return str(r["steps_to_0.9"]) if r["steps_to_0.9"] is not None else r["reason"]


def table(rows: list[dict]) -> str:
    """Return the learners' rows (:func:`collect`'s, as results.json holds them) as a markdown
    table."""
    lines = [
        "| learner | kind | seeds | cap (env steps) | steps to 0.9 (median) | seeds reaching 0.9 "
        "| greedy return / optimum at the cap |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        final = "-" if r["final_ratio"] is None else f"{r['final_ratio']:.3f}"
        lines.append(
            f"| {r['learner']} | {r['kind']} | {r['seeds']} | {r['cap']} | {_steps(r)} | "
            f"{r['reached']}/{r['seeds']} | {final} |"
        )
    return "\n".join(lines) + "\n"


def finish(results: list, context: Context, finished: dict) -> Section:
    """Return the table (markdown and CSV), the figure, the section and the claim."""
    from benchmarks.files import write_csv, write_text
    from benchmarks.sweep.plots import save_png

    budget = context.budget
    rows, curves = collect(results, context)
    out = Path(context.out)
    write_text(out / FILES["table"], table(rows))
    write_csv(
        out / FILES["csv"],
        ["learner", "kind", "seeds", "cap", "steps_to_0.9", "reached", "final_ratio", "reason"],
        [
            [
                r["learner"],
                r["kind"],
                r["seeds"],
                r["cap"],
                r["steps_to_0.9"],
                r["reached"],
                r["final_ratio"],
                r["reason"] or "",
            ]
            for r in rows
        ],
    )
    save_png(figure(curves), out / FILES["figure"])
    marl = "" if marl_installed() else f"\n\nVDN and MAPPO: {MARL_ABSENT}."
    markdown = f"""\
Kafka (10-step episodes from BCBCBC, optimum 60 clicks). Each deep learner's greedy policy is
evaluated while it learns: PPO's greedy lookup table every {budget.every} env steps, scored
exactly; VDN's and MAPPO's deterministic policy after every batch of {budget.marl_batch} frames
(one frame: one robot's env step), over one episode (exact: Kafka's actions never fail). Steps
to 0.9: the first evaluation at 0.9 of the optimum or above, median over seeds. The tabular
learners run once per budget ({", ".join(map(str, budget.tabular_budgets))} steps, the paper's
linear exploration over each run, {budget.tabular_seeds} seeds): their steps to 0.9 is the
smallest budget whose greedy table reaches it. The paper's budget is {STEPS} steps.{marl}

{table(rows)}
![greedy return ratio against env steps]({FILES["figure"]})
"""
    best = {r["learner"]: r["steps_to_0.9"] for r in rows}
    here = ", ".join(f"{n} {'not reached' if s is None else s}" for n, s in best.items())
    claim = Claim(
        "a lookup table per leg learns Kafka's gait in fewer env steps than deep MARL",
        f"{STEPS} steps (cooperative Q), no deep baseline",
        f"env steps to 0.9 of the optimum: {here}",
    )
    return Section(ID, TITLE, markdown, {"learners": rows}, list(FILES.values()), [claim])
