"""What the paper's discrete structure buys: discrete and continuous learners on the same body.

The paper cuts each leg's control into zones and basis behaviours and learns a gait on the robot
in 3000 steps (about 15 minutes of Kafka). Here every learner learns on the same MuJoCo body, at
the same 0.3 s control period, so that robot time is steps x 0.3 s for all:

- discrete, tabular: hysteretic Q and the paper's cooperative Q over ``KafkaPhysics`` (the
  paper's arguments: one table per leg role, linear exploration from 1 to 0 over the run), all
  seeds of a learner in one batch (:func:`agents.batched.learn_seeds` recording steps: bit for bit
  the separate runs, with every step's reward, clicks and fall);
- discrete, deep: PPO shared per leg (``shared_ppo``, :mod:`agents.ppo`, through the deep-learner
  base) over ``KafkaPhysics``, one run per seed with a :class:`agents.callbacks.CurveRecorder`;
- continuous: Stable-Baselines3 PPO and SAC over ``KafkaPhysicsContinuousCentral`` (a ``Box``
  over all 12 joints, the servo targets), their defaults, and PPO shared per leg (``leg_ppo``)
  over :class:`agents.sb3_continuous.ContinuousLegVecEnv` (each leg a sub-env: its own
  continuous observation and its role one-hot; SB3's defaults per robot step), one torch thread.

Every run records the reward (clicks less fall penalties), the clicks walked and the falls of
every step while learning (a continuous learner's diverging simulation counted as a fall, and
counted: :func:`learn_continuous`); after it, its greedy (deterministic) controller walks
``eval_steps`` control periods from ``BCBCBC``. The table: robot minutes until a window of the
learning curve (its reward: a robot that pushes the belt while falling does not walk) first
reaches 50% and 80% of the DP tripod's speed on the body (which walks without a fall), the greedy
speed at the budget, and falls per robot-minute while learning; the figure: the curves against
robot minutes (env steps on the top axis), one panel per rig (the treadmill and the ground).

The full budget, both rigs, 1791 CPU seconds measured (``COSTS``: about 15 minutes on 2 idle
cores), each learner's steps chosen so:

- tabular, 20 seeds of 3000 steps (15 robot-minutes, the paper's budget): cheap, batched;
- ``shared_ppo``, 5 seeds of 12k steps (60 robot-minutes, 4 times the paper's);
- central PPO and PPO per leg, 5 seeds of 20k steps (100 robot-minutes): a stated cap; measured
  at 60k steps (300 robot-minutes), both still fell on most steps and walked under 0.2
  clicks/step greedy (``BUDGETS``), so no affordable budget moves their 50% and 80% columns;
- SAC, 5 seeds of 8k steps (40 robot-minutes): the dearest per step (a gradient step per env
  step, half the run's CPU) and the one continuous learner that learns a gait in time (measured:
  past the tripod's speed by 8k, still rising), capped there.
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
TABULAR = ("hysteretic_q", "cooperative_q")
DEEP_DISCRETE = ("shared_ppo",)
DISCRETE = TABULAR + DEEP_DISCRETE
CONTINUOUS = ("ppo", "sac", "leg_ppo")
NAMES = {
    "shared_ppo": "PPO shared per leg",
    "ppo": "central PPO",
    "sac": "central SAC",
    "leg_ppo": "PPO shared per leg",
}
"""The deep learners' names in the README's table (its face column tells the two PPOs per leg
apart)."""
START = "BCBCBC"
PERIOD = 0.3
"""Seconds per step on both faces (the discrete face's decision period)."""


@dataclass(frozen=True)
class Budget:
    """What the experiment spends."""

    tabular_seeds: int
    """Seeds per tabular learner (learned as one batch)."""
    tabular_steps: int
    """Env steps per tabular run (the paper: 3000)."""
    deep_seeds: int
    """Seeds per deep learner (``shared_ppo``, PPO, SAC), one job each."""
    shared_ppo_steps: int
    """Env steps per ``shared_ppo`` run on the discrete face."""
    ppo_steps: int
    """Env steps per PPO run."""
    sac_steps: int
    """Env steps per SAC run (SAC trains after every step: far dearer per step)."""
    leg_ppo_steps: int
    """Robot steps per run of PPO shared per leg on the continuous face."""
    window: int
    """Steps per window of the learning curves (the unit of the times to 50% and 80%)."""
    eval_steps: int
    """Control periods the greedy controller walks after learning."""
    rigs: tuple[str, ...] = ("treadmill", "ground")
    """The body's rigs learned on (``"treadmill"``, ``"ground"``); each is a column of the
    table and a panel of the figure, and costs every job again."""


BUDGETS = {
    "full": Budget(20, 3000, 5, 12_000, 20_000, 8_000, 20_000, 100, 100),
    "quick": Budget(20, 3000, 1, 3000, 6_000, 2_000, 6_000, 100, 100),
    "smoke": Budget(2, 40, 1, 64, 64, 64, 64, 10, 10),
}
"""The full budget's deep caps, measured (seed 0, the treadmill, ``COSTS``' machine): central
PPO and PPO per leg, 60k steps (300 robot-minutes) each, still fell on most steps at the end
(last tenth's reward -8.9 and -2.2 clicks/step, greedy 0.18 and 0.19 against the tripod's 5.29),
so 20k (100 robot-minutes, nearly 7 times the paper's 15) is where they are capped; SAC passed
the tripod's speed within 8k (the last tenth 6.5 clicks/step, greedy 7.8), still rising: 8k (40
robot-minutes) is its cap, the dearest jobs of the run."""


def _curve(
    reward: np.ndarray, clicks: np.ndarray, fallen: np.ndarray, speed: float, diverged: int = 0
) -> dict:
    """A run's record as plain data (``diverged``: the steps whose simulation diverged, counted
    as falls)."""
    return {
        "reward": np.asarray(reward, dtype=float).tolist(),
        "clicks": np.asarray(clicks, dtype=float).tolist(),
        "fallen": np.asarray(fallen, dtype=int).tolist(),
        "speed": float(speed),
        "diverged": int(diverged),
    }


def learn_tabular(name: str, rig: str, seeds: list[int], steps: int, eval_steps: int) -> list:
    """Return a tabular learner's runs on ``KafkaPhysics`` on ``rig``, one per seed, in one batch:
    the reward, clicks and fall of every step while learning, and each greedy controller's clicks
    per step over ``eval_steps`` after."""
    from agents.batched import learn_seeds
    from benchmarks.reproduce.kafka import hyperparameters
    from hexapod_envs import kafka_physics_v0
    from hexapod_envs.physics import walk_body

    env = kafka_physics_v0.parallel_env(rig=rig)
    learners, record = learn_seeds(
        name, env, seeds, steps=steps, record="steps", **hyperparameters()
    )
    policies = np.stack(
        [learner.greedy_controller().joint_policy(env.model) for learner in learners]
    )
    walked = walk_body(
        env.model, policies, eval_steps, params=env.robots.params, init=START, robots=len(seeds)
    )
    return [
        _curve(record["reward"][i], record["clicks"][i], record["fallen"][i], walked.speed[i])
        for i in range(len(seeds))
    ]


def learn_discrete(name: str, rig: str, seed: int, steps: int, eval_steps: int) -> list:
    """Return one learner's run on ``KafkaPhysics`` on ``rig`` (``learn`` with a callback recording
    every robot step's reward and its infos' ``displacement`` and ``fallen``; a deep learner's
    robots are recorded batch step by batch step), and its greedy controller's clicks per step over
    ``eval_steps`` after."""
    from agents import LEARNERS
    from agents.callbacks import Callback
    from hexapod_envs import kafka_physics_v0
    from hexapod_envs.physics import walk_body

    log: dict[str, list] = {"reward": [], "clicks": [], "fallen": []}

    class StepLog(Callback):
        def on_step(self, transition, infos: dict) -> bool:
            info = next(iter(infos.values()))
            log["reward"].append(next(iter(transition.rewards.values())))
            log["clicks"].append(info["displacement"])
            log["fallen"].append(info["fallen"])
            return True

    env = kafka_physics_v0.parallel_env(rig=rig)
    learner = LEARNERS[name](env, seed=seed)
    learner.learn(env, steps=steps, callbacks=[StepLog()])
    policy = learner.greedy_controller().joint_policy(env.model)
    walked = walk_body(env.model, policy, eval_steps, params=env.robots.params, init=START)
    return [_curve(*(log[key][:steps] for key in ("reward", "clicks", "fallen")), walked.speed[0])]


def learn_continuous(name: str, rig: str, seed: int, steps: int, eval_steps: int) -> list:
    """Return one SB3 learner's run on the continuous face on ``rig`` (one torch thread): PPO or SAC
    (``ppo``, ``sac``: their defaults) over ``KafkaPhysicsContinuousCentral``, or PPO shared per leg
    (``leg_ppo``) over :class:`~agents.sb3_continuous.ContinuousLegVecEnv` of one robot (SB3's
    defaults per robot step: rollouts of 2048 robot steps, minibatches of 64 robot steps' legs).

    Servo targets set freely can make the simulation diverge (a
    :class:`~hexapod_envs.physics.PhysicsDivergence`: the torso thrown off, say); here that step
    counts as a fall that ends the episode (no clicks, the fall penalty), the robot is reset, and
    the run counts it (``diverged``).

    Returns the reward, clicks and falls of every robot step while learning, the divergences,
    and the deterministic policy's clicks per control period over ``eval_steps`` from
    ``BCBCBC`` after."""
    import gymnasium as gym
    import torch
    from stable_baselines3 import PPO, SAC
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.vec_env import DummyVecEnv, VecEnvWrapper

    import hexapod_envs  # noqa: F401  (registers the ids)
    from agents.sb3_continuous import ContinuousLegVecEnv
    from hexapod_envs.physics import PhysicsDivergence
    from hexapod_envs.presets import DISCRETE_ONLY, PRESETS

    torch.set_num_threads(1)
    log: dict[str, list] = {"reward": [], "clicks": [], "fallen": [], "diverged": []}
    fall = {"displacement": 0.0, "fallen": True, "TimeLimit.truncated": False}

    class StepLog(BaseCallback):
        """Records the first sub-env's (the robot's) every step."""

        def _on_step(self) -> bool:
            info = self.locals["infos"][0]
            log["reward"].append(float(self.locals["rewards"][0]))
            log["clicks"].append(info["displacement"])
            log["fallen"].append(info["fallen"])
            return True

    class CentralDivergenceAsFall(gym.Wrapper):
        """A diverging step of the central env as a fall ending the episode."""

        def step(self, action):
            try:
                return super().step(action)
            except PhysicsDivergence:
                log["diverged"].append(1)
                observation, info = self.env.reset()
                return observation, penalty, True, False, {**info, **fall}

    class LegDivergenceAsFall(VecEnvWrapper):
        """A diverging step of the per-leg robot as a fall ending its legs' episode."""

        def reset(self):
            return self.venv.reset()

        def step_wait(self):
            try:
                return self.venv.step_wait()
            except PhysicsDivergence:
                log["diverged"].append(1)
                observation = self.venv.reset()
                infos = [{**fall, "terminal_observation": o.copy()} for o in observation]
                n = self.num_envs
                return observation, np.full(n, penalty, np.float32), np.ones(n, bool), infos

    rollout = min(2048, steps)  # a smoke budget's
    if name == "leg_ppo":
        preset = PRESETS["Kafka"]
        options = {**preset.options(DISCRETE_ONLY), "rig": rig}
        env = LegDivergenceAsFall(ContinuousLegVecEnv(1, preset.max_cycles, options))
        config = env.venv.model.config
        batch = 64 * env.num_envs
        model = PPO("MlpPolicy", env, seed=seed, n_steps=rollout, batch_size=batch, device="cpu")
        walker = LegDivergenceAsFall(ContinuousLegVecEnv(1, None, options))
    else:
        env_id = "hexapod_envs/KafkaPhysicsContinuousCentral-v0"
        algorithm = {"ppo": PPO, "sac": SAC}[name]
        options = {"n_steps": rollout} if name == "ppo" else {}
        central = CentralDivergenceAsFall(gym.make(env_id, rig=rig))
        config = central.unwrapped.model.config
        model = algorithm("MlpPolicy", central, seed=seed, device="cpu", **options)
        unlimited = gym.make(env_id, rig=rig).unwrapped  # no time limit
        walker = DummyVecEnv([lambda: CentralDivergenceAsFall(unlimited)])
    penalty = -config.fall_penalty * config.clicks_per_stroke
    model.learn(total_timesteps=steps * model.env.num_envs, callback=StepLog())
    reward, clicks, fallen = (np.array(log[key][:steps]) for key in ("reward", "clicks", "fallen"))
    diverged = len(log["diverged"])
    walker.seed(seed)
    walker.set_options({"init": START})
    observation = walker.reset()
    walked = 0.0
    for _ in range(eval_steps):
        action, _ = model.predict(observation, deterministic=True)
        observation, _, _, infos = walker.step(action)
        walked += infos[0]["displacement"]
    return [_curve(reward, clicks, fallen, walked / eval_steps, diverged)]


COSTS = {
    "tabular": 0.00072,
    "shared_ppo": 0.0022,
    "ppo": 0.0013,
    "sac": 0.0125,
    "leg_ppo": 0.0015,
}
"""Seconds on one core per env step (a tabular batch: per step per seed), the mean of the two
rigs, measured one job at a time on a loaded machine (CPU seconds): tabular 0.72 ms on both rigs,
shared_ppo 2.4 and 2.0 ms (treadmill, ground), PPO 1.2 and 1.4 ms, PPO per leg 1.3 and 1.6 ms,
SAC 11.7 and 13.2 ms (a gradient step per env step). The full budget: tabular 174 s, shared_ppo
264 s, PPO 263 s, PPO per leg 290 s, SAC 996 s over both rigs, about 2000 s of jobs (under 17
minutes on 2 idle cores, the jobs' start-up and the figure aside). Measured, the full run
(``hexapod reproduce --only continuous``): 1791 CPU seconds, 1768 s wall on 2 cores shared with
a load of about 4 (so about 15 minutes on 2 idle ones)."""


def jobs(context: Context) -> list[Job]:
    """Return one job per rig and tabular learner (its seeds batched), and per rig, deep learner and
    seed; each returns a list of runs."""
    budget = context.budget
    module = __name__
    runs = []
    for rig in budget.rigs:
        tabular = list(range(context.seed, context.seed + (context.seeds or budget.tabular_seeds)))
        for name in TABULAR:
            args = (name, rig, tabular, budget.tabular_steps, budget.eval_steps)
            cost = COSTS["tabular"] * budget.tabular_steps * len(tabular)
            runs.append(Job(f"{name} {rig} seeds", f"{module}:learn_tabular", args, cost))
        deep = (
            ("shared_ppo", "learn_discrete", budget.shared_ppo_steps),
            ("ppo", "learn_continuous", budget.ppo_steps),
            ("sac", "learn_continuous", budget.sac_steps),
            ("leg_ppo", "learn_continuous", budget.leg_ppo_steps),
        )
        for name, function, steps in deep:
            for k in range(context.seeds or budget.deep_seeds):
                args = (name, rig, context.seed + k, steps, budget.eval_steps)
                cost = COSTS[name] * steps
                runs.append(Job(f"{name} {rig} seed {k}", f"{module}:{function}", args, cost))
    return runs


def dp_tripod_speed(rig: str = "treadmill") -> float:
    """Return the DP tripod's clicks per step on the body on ``rig``, 100 steps from ``BCBCBC``."""
    from hexapod_envs import kafka_physics_v0
    from hexapod_envs.analysis import tripod_policy
    from hexapod_envs.physics import walk_body

    env = kafka_physics_v0.parallel_env(rig=rig)
    policy = tripod_policy(env.model)
    return float(walk_body(env.model, policy, 100, params=env.robots.params, init=START).speed[0])


def minutes_to(reward: np.ndarray, window: int, target: float) -> float | None:
    """Robot minutes until the end of the first window of ``window`` steps whose mean reward
    (clicks less fall penalties) per step reaches ``target`` (None: never)."""
    n = len(reward) // window
    means = reward[: n * window].reshape(n, window).mean(axis=1)
    reached = np.flatnonzero(means >= target)
    return None if reached.size == 0 else (reached[0] + 1) * window * PERIOD / 60


def summary(runs: list[dict], window: int, tripod: float) -> dict:
    """Return a learner's row over its seeds: median minutes to 50% and 80% (a seed that never
    reaches it counts as infinitely slow; None: the median never reaches it), how many seeds reach
    each, the greedy speed at the budget (mean, and as a fraction of the tripod's) and falls per
    robot-minute while learning."""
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
    row["diverged"] = sum(r.get("diverged", 0) for r in runs)
    return row


def _minutes(value: float | None, reached: int, seeds: int) -> str:
    shown = "not reached" if value is None else f"{value:.2f}"
    return f"{shown} ({reached}/{seeds})"


def figure(curves: dict[str, dict[str, list[dict]]], window: int, tripods: dict[str, float]):
    """Plot the learning curves (mean reward over seeds, per window) against robot minutes, one
    panel per rig (``curves[rig][learner]``)."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(8.0 * len(curves), 4.5), layout="constrained")
    panels = np.atleast_1d(fig.subplots(1, len(curves)))
    for axes, (rig, learners) in zip(panels, curves.items(), strict=True):
        for name, runs in learners.items():
            n = min(len(r["reward"]) for r in runs) // window
            if n == 0:
                continue
            means = np.mean(
                [np.array(r["reward"][: n * window]).reshape(n, window).mean(axis=1) for r in runs],
                axis=0,
            )
            minutes = (np.arange(n) + 1) * window * PERIOD / 60
            axes.plot(minutes, means, label=f"{name} ({len(runs)} seeds)")
        for share, style in ((1.0, "--"), (0.8, ":"), (0.5, ":")):
            axes.axhline(share * tripods[rig], color="black", linestyle=style, linewidth=1)
        axes.set_xscale("log")
        axes.set_xlabel("simulated robot time (minutes)")
        axes.set_ylabel(f"reward / step, clicks less falls (window of {window} steps)")
        axes.set_title(f"{rig}: DP tripod {tripods[rig]:.2f} clicks/step (dashed)", fontsize=10)
        top = axes.secondary_xaxis(
            "top", functions=(lambda m: m * 60 / PERIOD, lambda s: s * PERIOD / 60)
        )
        top.set_xlabel("env steps")
        axes.legend(fontsize=8)
    return fig


def finish(results: list[list[dict]], context: Context, finished: dict) -> Section:
    """Return the table (a row per rig and learner), the figure and a CSV of every run's summary."""
    from benchmarks.files import write_csv
    from benchmarks.sweep.plots import save_png

    budget = context.budget
    curves: dict[str, dict[str, list[dict]]] = {}
    for job, runs in zip(jobs(context), results, strict=True):
        name, rig = job.args[:2]
        curves.setdefault(rig, {}).setdefault(name, []).extend(runs)
    tripods = {rig: dp_tripod_speed(rig) for rig in curves}
    rows = {
        rig: {name: summary(runs, budget.window, tripods[rig]) for name, runs in learners.items()}
        for rig, learners in curves.items()
    }
    face = {
        name: "discrete" if name in DISCRETE else "continuous" for name in DISCRETE + CONTINUOUS
    }
    tripod_text = ", ".join(f"{rig} {speed:.2f}" for rig, speed in tripods.items())
    lines = [
        f"DP tripod on the body: {tripod_text} clicks/step (100 steps from {START}); every "
        f"step is {PERIOD} s of robot time on both faces; windows of {budget.window} steps.",
        "",
        "| rig | learner | face | seeds | steps | robot-min to 50% | robot-min to 80% | greedy "
        "speed at the budget (clicks/step, / DP tripod) | falls per robot-minute while learning |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for rig, learners in rows.items():
        for name, row in learners.items():
            seeds = row["seeds"]
            lines.append(
                f"| {rig} | {name} | {face[name]} | {seeds} | {row['steps']} | "
                f"{_minutes(row['minutes_to_50'], row['reached_50'], seeds)} | "
                f"{_minutes(row['minutes_to_80'], row['reached_80'], seeds)} | "
                f"{row['speed']:.2f} ({row['speed_fraction']:.2f}) | "
                f"{row['falls_per_minute']:.2f} |"
            )
    out = Path(context.out)
    save_png(figure(curves, budget.window, tripods), out / FILES["figure"])
    write_csv(
        out / FILES["csv"],
        ["rig", "learner", "face", "seed", "steps", "greedy_speed", "falls"],
        [
            (rig, name, face[name], k, len(r["clicks"]), r["speed"], sum(r["fallen"]))
            for rig, learners in curves.items()
            for name, runs in learners.items()
            for k, r in enumerate(runs)
        ],
    )
    claims = [_claim(rig, learners, face) for rig, learners in rows.items()]
    markdown = "\n".join(lines) + f"\n\n![learning curves]({FILES['figure']})\n"
    return Section(
        ID,
        TITLE,
        markdown,
        {"tripod": tripods, "window": budget.window, "learners": rows},
        list(FILES.values()),
        claims,
    )


def _claim(rig: str, rows: dict[str, dict], face: dict[str, str]) -> Claim:
    """The paper's claim against one rig's rows: each face's fastest median time to 80% (or
    the robot time it spent without), and whether the discrete face is the faster."""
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
    spent = {
        f: max(row["steps"] for n, row in rows.items() if face[n] == f) * PERIOD / 60 for f in best
    }
    here = ", ".join(
        f"{f}: "
        + (f"not reached in {spent[f]:.0f} robot-min" if m is None else f"{m:.1f} robot-min")
        for f, m in best.items()
    )
    discrete, continuous = best["discrete"], best["continuous"]
    holds = discrete is not None and (continuous is None or discrete < continuous)
    here += "; the claim holds" if holds else "; the claim does not hold"
    return Claim(
        "zones and basis behaviours make a gait learnable on the robot within minutes",
        "3000 steps (about 15 minutes of Kafka), untested against continuous control",
        f"{rig}, fastest median to 80% of the DP tripod on the body: {here}",
    )
