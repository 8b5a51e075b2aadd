"""The continuous experiment (benchmarks/reproduce/experiments/continuous.py) on its smoke budget:
its jobs called in-process, its section from their results; and its measures on known curves."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from benchmarks.reproduce.experiment import Context, Section
from benchmarks.reproduce.experiments import continuous


def test_the_module_follows_the_experiment_contract():
    assert continuous.OPT_IN is True and continuous.NEEDS == ()
    assert set(continuous.BUDGETS) == {"full", "quick", "smoke"}
    for budget in continuous.BUDGETS.values():
        assert isinstance(budget, continuous.Budget)
    assert dataclasses.is_dataclass(continuous.Budget)


def test_smoke_jobs_in_process_and_the_section(tmp_path):
    budget = continuous.BUDGETS["smoke"]
    context = Context(tmp_path, 0, None, "smoke", budget)
    jobs = continuous.jobs(context)
    labels = [
        "hysteretic_q {} seeds",
        "cooperative_q {} seeds",
        "shared_ppo {} seed 0",
        "ppo {} seed 0",
        "sac {} seed 0",
        "leg_ppo {} seed 0",
    ]
    assert [job.label for job in jobs] == [
        label.format(rig) for rig in ("treadmill", "ground") for label in labels
    ]
    results = [job() for job in jobs]
    assert results == [json.loads(json.dumps(result)) for result in results]  # plain data
    for job, runs in zip(jobs, results, strict=True):
        seeds = job.args[2]
        assert len(runs) == (len(seeds) if isinstance(seeds, list) else 1)
        for result in runs:
            steps = job.args[3]
            assert len(result["reward"]) == len(result["clicks"]) == len(result["fallen"]) == steps
            fell = np.array(result["fallen"], dtype=bool)
            gap = np.array(result["clicks"]) - np.array(result["reward"])
            # the clicks, or a fall (SB3's VecEnvs hand the rewards over as float32)
            np.testing.assert_allclose(gap[~fell], 0, atol=1e-5)
            assert (gap[fell] > 0).all()
    assert results[0] == jobs[0]()  # a job is a function of its arguments
    assert results[0][0]["reward"] != results[6][0]["reward"]  # the rigs differ
    section = continuous.finish(results, context, {})
    assert isinstance(section, Section) and section.id == continuous.ID
    json.dumps(section.results)
    assert section.results["tripod"]["treadmill"] == pytest.approx(5.29, abs=0.01)
    for rig in ("treadmill", "ground"):
        learners = section.results["learners"][rig]
        assert set(learners) == set(continuous.DISCRETE + continuous.CONTINUOUS)
        assert learners["cooperative_q"]["seeds"] == 2 and learners["sac"]["seeds"] == 1
    for name in section.files:
        assert (tmp_path / name).stat().st_size > 0
    assert section.markdown.count("\n| ") == 1 + 2 * 6 and len(section.claims) == 2


def test_batched_tabular_runs_are_the_separate_runs():
    from agents import LEARNERS
    from agents.callbacks import CurveRecorder
    from benchmarks.reproduce.kafka import hyperparameters
    from hexapod_envs import kafka_physics_v0

    runs = continuous.learn_tabular("hysteretic_q", "treadmill", [3, 4], 30, 5)
    env = kafka_physics_v0.parallel_env()
    learner = LEARNERS["hysteretic_q"](env, seed=4, **hyperparameters())
    recorder = CurveRecorder()
    learner.learn(env, steps=30, callbacks=[recorder])
    np.testing.assert_allclose(runs[1]["reward"], recorder.step_reward, rtol=0, atol=1e-12)
    np.testing.assert_allclose(
        np.cumsum(runs[1]["clicks"]), recorder.run_odometer(), rtol=0, atol=1e-9
    )


def test_minutes_to_a_speed_and_the_summary_over_seeds():
    ramp = np.repeat([0.0, 1.0, 3.0, 5.0], 10)
    assert continuous.minutes_to(ramp, 10, 3.0) == pytest.approx(30 * 0.3 / 60)
    assert continuous.minutes_to(ramp, 10, 6.0) is None
    runs = [
        {"reward": ramp.tolist(), "clicks": ramp.tolist(), "fallen": [0] * 40, "speed": 5.0},
        {"reward": [0.0] * 40, "clicks": [1.0] * 40, "fallen": [1] * 40, "speed": 0.0},
    ]
    row = continuous.summary(runs, 10, 5.0)
    assert row["reached_50"] == 1 and row["minutes_to_50"] is None  # half the seeds never do
    assert row["speed"] == 2.5 and row["speed_fraction"] == 0.5
    assert row["falls_per_minute"] == pytest.approx(40 / (80 * 0.3 / 60))


def test_the_readme_block_says_whether_the_claim_holds_and_by_how_much():
    from benchmarks.reproduce.readme import continuous_findings

    fast = {"reward": [5.0] * 40, "clicks": [5.0] * 40, "fallen": [0] * 40, "speed": 5.0}
    late = {**fast, "reward": [0.0] * 30 + [5.0] * 10, "speed": 4.0}
    never = {**fast, "reward": [-1.0] * 40, "fallen": [1] * 40, "speed": 0.5}
    rigs = {
        "treadmill": {"hysteretic_q": [fast, fast], "sac": [never]},
        "ground": {"hysteretic_q": [late], "sac": [fast], "leg_ppo": [never]},
    }
    results = {
        "tripod": dict.fromkeys(rigs, 5.0),
        "window": 10,
        "learners": {
            rig: {name: continuous.summary(runs, 10, 5.0) for name, runs in learners.items()}
            for rig, learners in rigs.items()
        },
    }
    text = " ".join(continuous_findings({"continuous": results}).split())
    assert text.count("| treadmill |") == 2 and text.count("| ground |") == 3
    assert "| ground | PPO shared per leg | continuous | 1 | 40 (0.2) | not reached (0/1) |" in text
    assert "holds on the treadmill only:" in text
    assert "no continuous learner even 50% within its budget (up to 0.2 robot-minutes, 4 times" in (
        text
    )  # 0.05 robot-minutes to 80% on the treadmill
    assert "central SAC reaches 80% in a median 0.1 robot-minutes (1/1 seeds) first, 4.0 times" in (
        text
    )


@pytest.mark.parametrize("name", ["leg_ppo", "ppo"])
def test_a_diverging_simulation_counts_as_a_fall_and_the_run_goes_on(name, monkeypatch):
    from hexapod_envs.physics import PhysicsDivergence
    from hexapod_envs.physics.continuous import ContinuousBody

    step, calls = ContinuousBody.step, []

    def diverging_fifth(body, actions):
        calls.append(1)
        if len(calls) == 5:
            raise PhysicsDivergence("the simulation of robot 0 diverged (made to)")
        return step(body, actions)

    monkeypatch.setattr(ContinuousBody, "step", diverging_fifth)
    [run] = continuous.learn_continuous(name, "treadmill", 0, 20, 3)
    assert run["diverged"] == 1 and len(run["reward"]) == 20 and len(calls) > 20
    assert run["fallen"][4] == 1 and run["clicks"][4] == 0.0 and run["reward"][4] == -12.0
