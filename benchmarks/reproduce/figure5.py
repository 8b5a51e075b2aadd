"""The paper's Figure 5: cooperative Q-learning on Kafka, over the 3000 steps of one run.

Three panels, as the paper's: (top) the odometer position against time, over the whole run (the
treadmill's odometer does not reset between episodes); (middle) its slope, computed as the paper
does, by fitting a cubic to the odometer and taking the analytic derivative: roughly the robot's
instantaneous speed; (bottom) ``p_explore`` against time. The final speed is read two ways: the
cubic's slope at the last step, and the greedy controller's speed on a long rollout after learning.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from numpy.polynomial import Polynomial

from benchmarks.display import cycle_summary
from benchmarks.files import write_csv
from benchmarks.reproduce import figure6
from benchmarks.reproduce.kafka import PAPER_SPEED, START
from benchmarks.reproduce.kafka_run import KafkaRun, run_kafka
from benchmarks.sweep.plots import save_png
from hexapod_envs import analysis

FILES = {"figure": "figure5.png", "steps_csv": "figure5_steps.csv"}
STEP_COLUMNS = (
    "step",
    "episode",
    "zones",
    "reward",
    "fallen",
    "odometer",
    "odometer_cubic",
    "slope_cubic",
    "p_explore",
)
LATE_STEPS = 300
"""The last steps of the run (its last 30 episodes) whose measured speed is reported too."""


def cubic_fit(run: KafkaRun) -> tuple[np.ndarray, np.ndarray]:
    """Return ``(fitted odometer, its analytic slope)`` per step of a cubic least-squares fit."""
    t = np.arange(1, run.steps + 1, dtype=np.float64)
    cubic = Polynomial.fit(t, run.odometer, 3)
    return cubic(t), cubic.deriv()(t)


def tripod_speed(run: KafkaRun) -> float:
    """Return the tripod's speed on the run's robot (clicks per step)."""
    return analysis.classify_cycle(run.model, analysis.tripod_cycle(run.model)).speed


def figure(run: KafkaRun):
    """Plot the three panels."""
    from matplotlib.figure import Figure

    fitted, slope = cubic_fit(run)
    t = np.arange(1, run.steps + 1)
    tripod, optimum = tripod_speed(run), run.metrics["optimal_gain"]
    fig = Figure(figsize=(8.0, 8.0), layout="constrained")
    top, middle, bottom = fig.subplots(3, 1, sharex=True)
    top.plot(t, run.odometer, label="odometer")
    top.plot(t, fitted, "--", color="black", linewidth=1, label="cubic fit")
    top.set_ylabel("odometer position (clicks)")
    title = f"Cooperative Q-learning on Kafka ({run.steps} steps, seed {run.spec.seed})"
    top.set_title(title, fontsize=10)
    top.legend(fontsize=8)

    episode_speed = np.bincount(run.episode, weights=np.diff(run.odometer, prepend=0.0))
    episode_speed /= np.bincount(run.episode)
    ends = np.flatnonzero(np.diff(run.episode, append=-1) != 0) + 1
    middle.plot(ends, episode_speed, ".", color="0.7", markersize=3, label="per episode")
    middle.plot(t, slope, color="tab:blue", linewidth=2, label="slope of the cubic")
    label = "tripod = DP optimum" if np.isclose(tripod, optimum) else "tripod"
    middle.axhline(tripod, color="black", linestyle="--", label=f"{label}: {tripod:g}")
    if not np.isclose(tripod, optimum):
        middle.axhline(optimum, color="grey", linestyle="--", label=f"DP optimum: {optimum:g}")
    greedy = run.metrics["speed"]
    label = f"greedy controller after learning: {greedy:.3g}"
    middle.axhline(greedy, color="tab:red", linestyle=":", label=label)
    middle.set_ylabel("speed (clicks / time step)")
    middle.set_ylim(min(0.0, slope.min(), episode_speed.min()) - 0.2, 1.1 * max(tripod, optimum))
    middle.legend(fontsize=8, loc="lower center", bbox_to_anchor=(0.5, 1.0), ncol=2)

    bottom.plot(t, run.p_explore, color="tab:purple")
    bottom.set_ylabel("p_explore")
    bottom.set_xlabel("time step")
    bottom.set_ylim(-0.03, 1.03)
    return fig


def write(run: KafkaRun, out: Path) -> list[str]:
    fitted, slope = cubic_fit(run)
    names = run.model.discretization.format
    write_csv(
        out / FILES["steps_csv"],
        STEP_COLUMNS,
        zip(
            range(1, run.steps + 1),
            run.episode.tolist(),
            [names(z) for z in run.zones],
            run.reward.tolist(),
            run.fallen.astype(int).tolist(),
            run.odometer.tolist(),
            fitted.tolist(),
            slope.tolist(),
            run.p_explore.tolist(),
            strict=True,
        ),
    )
    save_png(figure(run), out / FILES["figure"])
    return list(FILES.values())


def job(seed: int, long_run_steps: int, out: str) -> dict:
    """Return the run of Figures 5 and 6: learn, write both figures; what the report needs."""
    run = run_kafka(seed, long_run_steps)
    files = [*write(run, Path(out)), *figure6.write(run, Path(out))]
    return {"figure5": headline(run), "figure6": figure6.headline(run), "files": files}


def headline(run: KafkaRun) -> dict:
    """Return the numbers of results.json."""
    _, slope = cubic_fit(run)
    late = run.odometer[-1] - run.odometer[-LATE_STEPS - 1]
    metrics = run.metrics
    policy = run.controller.joint_policy(run.model)
    start = run.model.encode_state(run.model.parse_init(START))
    cycle = analysis.cycle_from(analysis.successors(run.model, policy), int(start))
    gait = analysis.classify_cycle(run.model, cycle)
    return {
        "seed": run.spec.seed,
        "steps": run.steps,
        "episodes": int(run.episode[-1]) + 1,
        "final_odometer": float(run.odometer[-1]),
        "final_slope": float(slope[-1]),
        "late_speed": float(late / LATE_STEPS),
        "greedy_speed": metrics["speed"],
        "greedy_return": metrics["greedy_return"],
        "return_ratio": metrics["return_ratio"],
        "optimal_return": metrics["optimal_return"],
        "optimal_gain": metrics["optimal_gain"],
        "tripod_speed": tripod_speed(run),
        "paper_speed": PAPER_SPEED,
        "greedy_cycle": cycle_summary(run.model, policy, START),
        "greedy_period": gait.period,
        "greedy_is_tripod": gait.is_tripod,
    }
