"""The TPE search of cooperative Q-learning as a reproduction experiment: its smoke budget run
in-process, its determinism in the seed, its scores against the sensitivity study's, its files."""

from __future__ import annotations

from dataclasses import asdict

import numpy as np
import pytest
from sections import checked_table

from benchmarks.reproduce import sensitivity
from benchmarks.reproduce.experiment import Context
from benchmarks.reproduce.experiments import search

PNG = b"\x89PNG\r\n\x1a\n"
SEED = 5


def context(out, seed: int = SEED, budget=None) -> Context:
    return Context(out, seed, None, "smoke", budget or search.BUDGETS["smoke"])


def run(ctx: Context) -> list:
    return [job() for job in search.jobs(ctx)]


@pytest.fixture(scope="module")
def searched(tmp_path_factory):
    ctx = context(tmp_path_factory.mktemp("search"))
    results = run(ctx)
    return ctx, results, search.finish(results, ctx, {})


def test_every_budget_is_a_search_and_the_full_one_is_at_least_100_by_30():
    for budget in search.BUDGETS.values():
        assert 1 <= budget.startup_trials <= budget.trials
    full = search.BUDGETS["full"]
    assert full.trials >= 100 and full.seeds >= 30 and full.steps == sensitivity.STEPS


def test_one_row_per_trial_the_paper_first_and_the_running_best(searched):
    ctx, results, section = searched
    trials = results[0]["trials"]
    budget = ctx.budget
    assert len(trials) == budget.trials
    rows = search.summarise(trials, ctx.seed)
    assert [row["trial"] for row in rows] == list(range(budget.trials))
    assert trials[0]["params"] == search.PAPER_TRIAL
    means = [np.mean(trial["speed"]) for trial in trials]
    assert [row["speed_mean"] for row in rows] == pytest.approx(means)
    assert [row["best_so_far"] for row in rows] == pytest.approx(np.maximum.accumulate(means))
    assert section.results["best"]["speed_mean"] == pytest.approx(max(means))
    assert section.results["trials"] == budget.trials
    assert section.results["seeds"] == budget.seeds
    for trial in trials:
        assert len(trial["speed"]) == budget.seeds
        for name, distribution in search.space().items():
            value = trial["params"][name]
            if name == "share":
                assert value in distribution.choices
            else:
                assert distribution.low <= value <= distribution.high


def test_the_paper_trial_scores_as_the_sensitivity_study_scores(searched):
    ctx, results, _ = searched
    budget = ctx.budget
    seeds = list(range(ctx.seed, ctx.seed + budget.seeds))
    expected = sensitivity.score_setting(
        asdict(sensitivity.PAPER), seeds, budget.steps, budget.long_run_steps
    )
    assert results[0]["trials"][0]["speed"] == [m["speed"] for m in expected]
    assert results[0]["trials"][0]["return_ratio"] == [m["return_ratio"] for m in expected]


def test_the_best_setting_is_learned_again_on_fresh_seeds(searched):
    ctx, results, section = searched
    budget, held_out = ctx.budget, results[0]["held_out"]
    best = section.results["best"]
    assert held_out["params"] == {name: best[name] for name in search.PARAMETERS}
    assert held_out["seeds"] == list(range(ctx.seed + budget.seeds, ctx.seed + 2 * budget.seeds))
    again = search.score_trial(held_out["params"], held_out["seeds"], budget.steps,
                               budget.long_run_steps)  # fmt: skip
    assert held_out["speed"] == [m["speed"] for m in again]
    assert section.results["best_held_out"]["speed_mean"] == pytest.approx(
        np.mean(held_out["speed"])
    )


def test_the_same_seed_proposes_the_same_trials_another_seed_others(searched, tmp_path):
    _, results, _ = searched
    assert run(context(tmp_path)) == results
    other = run(context(tmp_path, seed=SEED + 1))[0]["trials"]
    assert other[0]["params"] == search.PAPER_TRIAL  # the enqueued first trial
    assert [t["params"] for t in other[1:]] != [t["params"] for t in results[0]["trials"][1:]]


def test_files_and_section(searched):
    ctx, _, section = searched
    table = checked_table(search, ctx, section)
    assert len(table) == ctx.budget.trials
    assert float(table[0]["gamma"]) == sensitivity.GAMMA and table[0]["share"] == "roles"
    lines = (ctx.out / search.FILES["markdown"]).read_text().splitlines()
    assert len(lines) == 2 + ctx.budget.trials
    assert (ctx.out / search.FILES["figure"]).read_bytes().startswith(PNG)
    assert section.results["reaches_paper_speed"] is (
        section.results["best"]["speed_mean"] >= 0.9 * 6.0
    )
    [claim] = section.claims
    assert f"{section.results['best']['speed_mean']:.2f}" in claim.here
