"""What the paper's discrete structure buys: discrete and continuous learners on the same body.

The paper cuts each leg's control into zones and basis behaviours and learns a gait on the robot
in 3000 steps (about 15 minutes of Kafka). Here every learner learns on the same MuJoCo body, on
the treadmill, at the same 0.3 s control period, so that robot time is steps x 0.3 s for all:

- discrete: hysteretic Q and the paper's cooperative Q over ``KafkaPhysics`` (the paper's
  arguments: one table per leg role, linear exploration from 1 to 0 over the run), one run per
  seed (``learn`` with a :class:`agents.callbacks.CurveRecorder`: the falls while learning need
  each step, which :func:`agents.batched.learn_seeds` does not return);
- continuous: Stable-Baselines3 PPO and SAC over ``KafkaPhysicsContinuousCentral`` (a ``Box``
  over all 12 joints, the servo targets), their defaults, one torch thread.

Every run records the reward (clicks less fall penalties), the clicks walked and the falls of
every step while learning; after it, its greedy (deterministic) controller walks 100 control
periods from ``BCBCBC``. The table: robot minutes until a window of the learning curve (its
reward: a robot that pushes the belt while falling does not walk) first reaches 50% and 80% of
the DP tripod's speed on the body (which walks without a fall), the greedy speed at the budget,
and falls per robot-minute while learning; the figure: the curves against robot minutes (env
steps on the top axis). The ground rig and PPO shared per leg are not run.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from benchmarks.reproduce.experiment import Claim, Context, Section
from benchmarks.reproduce.jobs import Job

ID = "continuous"
TITLE = "Continuous control on the same body: what the discrete structure buys"
NEEDS: tuple[str, ...] = ()
OPT_IN = True
FILES = {"figure": "continuous_curves.png", "csv": "continuous_runs.csv"}
DISCRETE = ("hysteretic_q", "cooperative_q")
CONTINUOUS = ("ppo", "sac")
START = "BCBCBC"
PERIOD = 0.3
"""Seconds per step on both faces (the discrete face's decision period)."""


@dataclass(frozen=True)
class Budget:
    """What the experiment spends."""

    discrete_seeds: int
    """Seeds per discrete learner."""
    discrete_steps: int
    """Env steps per discrete run (the paper: 3000)."""
    continuous_seeds: int
    """Seeds per continuous learner."""
    ppo_steps: int
    """Env steps per PPO run."""
    sac_steps: int
    """Env steps per SAC run (SAC trains after every step: far dearer per step)."""
    window: int
    """Steps per window of the learning curves (the unit of the times to 50% and 80%)."""
    eval_steps: int
    """Control periods the greedy controller walks after learning."""


BUDGETS = {
    "full": Budget(5, 3000, 3, 60_000, 8_000, 100, 100),
    "quick": Budget(3, 3000, 1, 12_000, 2_000, 100, 100),
    "smoke": Budget(1, 40, 1, 64, 64, 10, 10),
}


def _curve(reward: np.ndarray, clicks: np.ndarray, fallen: np.ndarray, speed: float) -> dict:
    """A run's record as plain data."""
    return {
        "reward": reward.astype(float).tolist(),
        "clicks": clicks.astype(float).tolist(),
        "fallen": fallen.astype(int).tolist(),
        "speed": float(speed),
    }


def learn_discrete(name: str, seed: int, steps: int, eval_steps: int) -> dict:
    """One discrete learner's run on ``KafkaPhysics``: the clicks and falls of every step while
    learning, and its greedy controller's clicks per step over ``eval_steps`` after."""
    from agents import LEARNERS
    from agents.callbacks import CurveRecorder
    from benchmarks.reproduce.kafka import hyperparameters
    from hexapod_envs import kafka_physics_v0
    from hexapod_envs.physics import walk_body

    env = kafka_physics_v0.parallel_env()
    learner = LEARNERS[name](env, seed=seed, **hyperparameters())
    recorder = CurveRecorder()
    learner.learn(env, steps=steps, callbacks=[recorder])
    clicks = np.diff(recorder.run_odometer(), prepend=0.0)
    reward = np.asarray(recorder.step_reward)
    fallen = (clicks - reward) > env.model.fall_clicks / 2  # the penalty: a fall
    policy = learner.greedy_controller().joint_policy(env.model)
    walked = walk_body(env.model, policy, eval_steps, init=START)
    return _curve(reward, clicks, fallen, walked.speed[0])


def learn_continuous(name: str, seed: int, steps: int, eval_steps: int) -> dict:
    """One SB3 learner's run on ``KafkaPhysicsContinuousCentral`` (its defaults, one torch
    thread): the clicks and falls of every step while learning, and its deterministic policy's
    clicks per control period over ``eval_steps`` from ``BCBCBC`` after."""
    import gymnasium as gym
    import torch
    from stable_baselines3 import PPO, SAC

    import hexapod_envs  # noqa: F401  (registers the ids)

    torch.set_num_threads(1)
    log: dict[str, list] = {"reward": [], "clicks": [], "fallen": []}

    class StepLog(gym.Wrapper):
        def step(self, action):
            result = super().step(action)
            log["reward"].append(result[1])
            log["clicks"].append(result[4]["displacement"])
            log["fallen"].append(result[4]["fallen"])
            return result

    env = StepLog(gym.make("hexapod_envs/KafkaPhysicsContinuousCentral-v0"))
    algorithm = {"ppo": PPO, "sac": SAC}[name]
    options = {"n_steps": min(2048, steps)} if name == "ppo" else {}  # a smoke budget's rollout
    model = algorithm("MlpPolicy", env, seed=seed, device="cpu", verbose=0, **options)
    model.learn(total_timesteps=steps)
    reward, clicks, fallen = (np.array(log[key][:steps]) for key in ("reward", "clicks", "fallen"))
    walker = gym.make("hexapod_envs/KafkaPhysicsContinuousCentral-v0").unwrapped
    observation, _ = walker.reset(seed=seed, options={"init": START})
    walked = 0.0
    for _ in range(eval_steps):
        action, _ = model.predict(observation, deterministic=True)
        observation, _, _, _, info = walker.step(action)
        walked += info["displacement"]
    return _curve(reward, clicks, fallen, walked / eval_steps)


def jobs(context: Context) -> list[Job]:
    """One job per learner and seed."""
    budget = context.budget
    module = __name__
    runs = []
    for name in DISCRETE:
        for k in range(context.seeds or budget.discrete_seeds):
            args = (name, context.seed + k, budget.discrete_steps, budget.eval_steps)
            runs.append(Job(f"{name} seed {k}", f"{module}:learn_discrete", args, 0.0013 * args[2]))
    for name, steps, cost in (("ppo", budget.ppo_steps, 0.0018), ("sac", budget.sac_steps, 0.017)):
        for k in range(context.seeds or budget.continuous_seeds):
            args = (name, context.seed + k, steps, budget.eval_steps)
            runs.append(Job(f"{name} seed {k}", f"{module}:learn_continuous", args, cost * steps))
    return runs


def dp_tripod_speed() -> float:
    """The DP tripod's clicks per step on the body, 100 steps from ``BCBCBC``."""
    from hexapod_envs import kafka_physics_v0
    from hexapod_envs.analysis import tripod_policy
    from hexapod_envs.physics import walk_body

    model = kafka_physics_v0.parallel_env().model
    return float(walk_body(model, tripod_policy(model), 100, init=START).speed[0])


def minutes_to(reward: np.ndarray, window: int, target: float) -> float | None:
    """Robot minutes until the end of the first window of ``window`` steps whose mean reward
    (clicks less fall penalties) per step reaches ``target`` (None: never)."""
    n = len(reward) // window
    means = reward[: n * window].reshape(n, window).mean(axis=1)
    reached = np.flatnonzero(means >= target)
    return None if reached.size == 0 else (reached[0] + 1) * window * PERIOD / 60


def summary(runs: list[dict], window: int, tripod: float) -> dict:
    """A learner's row over its seeds: median minutes to 50% and 80% (a seed that never reaches
    it counts as infinitely slow; None: the median never reaches it), how many seeds reach
    each, the greedy speed at the budget (mean, and as a fraction of the tripod's) and falls
    per robot-minute while learning."""
    row: dict = {"seeds": len(runs), "steps": len(runs[0]["clicks"])}
    for share in (50, 80):
        times = [minutes_to(np.array(r["reward"]), window, share / 100 * tripod) for r in runs]
        row[f"reached_{share}"] = sum(t is not None for t in times)
        median = float(np.median([np.inf if t is None else t for t in times]))
        row[f"minutes_to_{share}"] = median if np.isfinite(median) else None
    speeds = [r["speed"] for r in runs]
    row["speed"] = float(np.mean(speeds))
    row["speed_fraction"] = row["speed"] / tripod
    minutes = sum(len(r["clicks"]) for r in runs) * PERIOD / 60
    row["falls_per_minute"] = sum(sum(r["fallen"]) for r in runs) / minutes
    return row


def _minutes(value: float | None, reached: int, seeds: int) -> str:
    shown = "not reached" if value is None else f"{value:.2f}"
    return f"{shown} ({reached}/{seeds})"


def figure(curves: dict[str, list[dict]], window: int, tripod: float):
    """The learning curves (mean reward over seeds, per window) against robot minutes."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(8.0, 4.5), layout="constrained")
    axes = fig.subplots()
    for name, runs in curves.items():
        n = min(len(r["reward"]) for r in runs) // window
        if n == 0:
            continue
        means = np.mean(
            [np.array(r["reward"][: n * window]).reshape(n, window).mean(axis=1) for r in runs],
            axis=0,
        )
        minutes = (np.arange(n) + 1) * window * PERIOD / 60
        axes.plot(minutes, means, label=name)
    for share, style in ((1.0, "--"), (0.8, ":"), (0.5, ":")):
        axes.axhline(share * tripod, color="black", linestyle=style, linewidth=1)
    axes.set_xscale("log")
    axes.set_xlabel("simulated robot time (minutes)")
    axes.set_ylabel(f"reward / step, clicks less falls (window of {window} steps)")
    axes.set_title(
        f"Learning on the body; DP tripod {tripod:.2f} clicks/step (dashed)", fontsize=10
    )
    top = axes.secondary_xaxis(
        "top", functions=(lambda m: m * 60 / PERIOD, lambda s: s * PERIOD / 60)
    )
    top.set_xlabel("env steps")
    axes.legend(fontsize=8)
    return fig


def finish(results: list[dict], context: Context, finished: dict) -> Section:
    """The table, the figure and a CSV of every run's summary."""
    from benchmarks.files import write_csv
    from benchmarks.sweep.plots import save_png

    budget = context.budget
    names = [job.label.rsplit(" seed ", 1)[0] for job in jobs(context)]
    curves: dict[str, list[dict]] = {}
    for name, result in zip(names, results, strict=True):
        curves.setdefault(name, []).append(result)
    tripod = dp_tripod_speed()
    rows = {name: summary(runs, budget.window, tripod) for name, runs in curves.items()}
    face = {name: "discrete" if name in DISCRETE else "continuous" for name in rows}
    lines = [
        f"DP tripod on the body: {tripod:.2f} clicks/step (100 steps from {START}); every "
        f"step is {PERIOD} s of robot time on both faces; windows of {budget.window} steps.",
        "",
        "| learner | face | steps | robot-min to 50% | robot-min to 80% | greedy speed at the "
        "budget (clicks/step, / DP tripod) | falls per robot-minute while learning |",
        "|---|---|---|---|---|---|---|",
    ]
    for name, row in rows.items():
        seeds = row["seeds"]
        lines.append(
            f"| {name} | {face[name]} | {row['steps']} | "
            f"{_minutes(row['minutes_to_50'], row['reached_50'], seeds)} | "
            f"{_minutes(row['minutes_to_80'], row['reached_80'], seeds)} | "
            f"{row['speed']:.2f} ({row['speed_fraction']:.2f}) | {row['falls_per_minute']:.2f} |"
        )
    out = Path(context.out)
    save_png(figure(curves, budget.window, tripod), out / FILES["figure"])
    write_csv(
        out / FILES["csv"],
        ["learner", "face", "seed", "steps", "greedy_speed", "falls"],
        [
            (name, face[name], k, len(r["clicks"]), r["speed"], sum(r["fallen"]))
            for name, runs in curves.items()
            for k, r in enumerate(runs)
        ],
    )
    best = {
        f: min(
            (
                row["minutes_to_80"]
                for n, row in rows.items()
                if face[n] == f and row["minutes_to_80"]
            ),
            default=None,
        )
        for f in ("discrete", "continuous")
    }
    here = ", ".join(
        f"{f}: {'not reached' if m is None else f'{m:.1f} robot-min'}" for f, m in best.items()
    )
    claim = Claim(
        "zones and basis behaviours make a gait learnable on the robot within minutes",
        "3000 steps (about 15 minutes of Kafka), untested against continuous control",
        f"fastest to 80% of the DP tripod on the body: {here}",
    )
    markdown = "\n".join(lines) + f"\n\n![learning curves]({FILES['figure']})\n"
    return Section(
        ID, TITLE, markdown, {"tripod": tripod, "learners": rows}, list(FILES.values()), [claim]
    )
