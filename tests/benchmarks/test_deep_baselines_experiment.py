"""The deep baselines (benchmarks/reproduce/experiments/deep_baselines.py) on their smoke budget:
their jobs called in-process, the section from their results; and the steps to 0.9 on known
curves."""

from __future__ import annotations

import csv
import dataclasses
import json

import pytest

from benchmarks.reproduce.experiment import Context, Section
from benchmarks.reproduce.experiments import EXPERIMENTS, deep_baselines, select

LEARNERS = deep_baselines.TABULAR + deep_baselines.DEEP + deep_baselines.MARL


def test_the_module_is_an_opt_in_experiment():
    assert deep_baselines in EXPERIMENTS and deep_baselines.OPT_IN is True
    assert deep_baselines not in select() and deep_baselines in select(["deep_baselines"])
    assert set(deep_baselines.BUDGETS) == {"full", "quick", "smoke"}
    assert dataclasses.is_dataclass(deep_baselines.Budget)
    assert deep_baselines.BUDGETS["full"].seeds >= 3


def test_smoke_jobs_in_process_and_the_section(tmp_path):
    budget = deep_baselines.BUDGETS["smoke"]
    context = Context(tmp_path, 0, None, "smoke", budget)
    jobs = deep_baselines.jobs(context)
    labels = [job.label for job in jobs]
    marl = deep_baselines.marl_installed()
    expected = ["shared_ppo seed 0", "central_ppo seed 0"]
    expected += ["vdn seed 0", "mappo seed 0"] if marl else []
    expected += [f"{n} {s}" for n in deep_baselines.TABULAR for s in budget.tabular_budgets]
    assert labels == expected
    results = [job() for job in jobs]
    assert results == [json.loads(json.dumps(result)) for result in results]  # plain data
    for job, result in zip(jobs, results, strict=True):
        if " seed " in job.label:  # a curve: evaluations up to the cap, none above the optimum
            assert result["steps"] == sorted(result["steps"]) and result["steps"]
            assert result["steps"][-1] <= job.args[2] + 100
            assert len(result["ratio"]) == len(result["steps"])
            assert all(r <= 1.0 + 1e-9 for r in result["ratio"])
        else:  # a ratio per tabular seed
            assert len(result) == budget.tabular_seeds
    section = deep_baselines.finish(results, context, {})
    assert isinstance(section, Section) and section.id == deep_baselines.ID
    json.dumps(section.results)
    rows = {r["learner"]: r for r in section.results["learners"]}
    assert set(rows) == set(LEARNERS)
    for r in rows.values():
        steps = r["steps_to_0.9"]
        assert (isinstance(steps, int) and r["reason"] is None) or (steps is None and r["reason"])
    for name in deep_baselines.MARL:
        assert rows[name]["seeds"] == (1 if marl else 0)
        assert (rows[name]["reason"] == deep_baselines.MARL_ABSENT) is not marl
    for name in section.files:
        assert (tmp_path / name).stat().st_size > 0
    with open(tmp_path / deep_baselines.FILES["csv"]) as f:
        assert [line["learner"] for line in csv.DictReader(f)] == list(LEARNERS)
    assert section.markdown.count("\n| ") == 1 + len(LEARNERS) and len(section.claims) == 1


def test_steps_to_the_share_of_the_optimum_on_known_curves():
    curve = {"steps": [100, 200, 300], "ratio": [0.5, 0.9, 1.0]}
    assert deep_baselines.first_at(curve) == 200
    assert deep_baselines.first_at(curve, 0.95) == 300
    assert deep_baselines.first_at(curve, 1.01) is None
    row = deep_baselines.row("x", "deep", [200, None, None], 300, [1.0])
    assert row["steps_to_0.9"] is None and "1/3" in row["reason"]  # the median seed never did
    row = deep_baselines.row("x", "deep", [200, 100, None], 300, [1.0, 0.5])
    assert row["steps_to_0.9"] == 200 and row["reason"] is None
    assert row["final_ratio"] == pytest.approx(0.75)
