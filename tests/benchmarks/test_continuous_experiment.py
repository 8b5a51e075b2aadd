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
    assert [job.label for job in jobs] == [
        "hysteretic_q seed 0",
        "cooperative_q seed 0",
        "ppo seed 0",
        "sac seed 0",
    ]
    results = [job() for job in jobs]
    assert results == [json.loads(json.dumps(result)) for result in results]  # plain data
    for job, result in zip(jobs, results, strict=True):
        steps = job.args[2]
        assert len(result["reward"]) == len(result["clicks"]) == len(result["fallen"]) == steps
        fell = np.array(result["fallen"], dtype=bool)
        gap = np.array(result["clicks"]) - np.array(result["reward"])
        np.testing.assert_allclose(gap[~fell], 0, atol=1e-9)  # a reward is the clicks, or a fall
        assert (gap[fell] > 0).all()
    assert results[0] == jobs[0]()  # a job is a function of its arguments
    section = continuous.finish(results, context, {})
    assert isinstance(section, Section) and section.id == continuous.ID
    json.dumps(section.results)
    assert section.results["tripod"] == pytest.approx(5.29, abs=0.01)
    assert set(section.results["learners"]) == {"hysteretic_q", "cooperative_q", "ppo", "sac"}
    for name in section.files:
        assert (tmp_path / name).stat().st_size > 0
    assert section.markdown.count("\n| ") == 1 + 4 and len(section.claims) == 1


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
