"""The experiments "seeds at the optimum" and "the body at full seeds", run in-process at their
smoke budgets against the experiment contract (benchmarks/reproduce/experiment.py): their jobs,
tables, figures and numbers; the tripod's cells and the visit counts they rest on."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

from agents.batched import learn_seeds
from agents.registry import LEARNERS, TABULAR_LEARNERS
from benchmarks.reproduce.experiment import Context, Section
from benchmarks.reproduce.experiments import body_seeds, seeds_at_optimum
from hexapod_envs import cruse_v0, kafka_v0


def run(module, tmp_path, seeds=None) -> Section:
    context = Context(tmp_path, 0, seeds, "smoke", module.BUDGETS["smoke"])
    jobs = module.jobs(context)
    assert all(job.cost > 0 for job in jobs)
    return module.finish([job() for job in jobs], context, {})


def test_the_budgets_are_the_contracts():
    for module in (seeds_at_optimum, body_seeds):
        assert set(module.BUDGETS) == {"full", "quick", "smoke"}
        assert module.NEEDS == () and module.OPT_IN is False
    assert seeds_at_optimum.BUDGETS["full"] == seeds_at_optimum.Budget(seeds=200, steps=3000)
    assert body_seeds.BUDGETS["full"].seeds >= 20 and body_seeds.BUDGETS["full"].steps == 3000


def test_wilson_intervals_match_the_formula_and_contain_the_share():
    low, high = seeds_at_optimum.wilson(195, 200)
    assert low == pytest.approx(0.94282, abs=1e-5) and high == pytest.approx(0.98927, abs=1e-5)
    assert seeds_at_optimum.wilson(0, 200) == (0.0, pytest.approx(0.018845, abs=1e-5))
    for k in range(0, 21):
        low, high = seeds_at_optimum.wilson(k, 20)
        assert 0 <= low <= k / 20 <= high <= 1


@pytest.mark.parametrize("module", [kafka_v0, cruse_v0])
def test_the_tripod_cells_step_the_env_along_the_tripod(module):
    from hexapod_envs.analysis import tripod_cycle

    env = module.parallel_env()
    model = env.model
    rows, actions = seeds_at_optimum.tripod_cells(env)
    cycle = tripod_cycle(model)
    n_legs = model.n_legs
    start = model.decode_state(cycle[:1])[0]
    zones = "".join(model.discretization.names[z] for z in start)
    layout = LEARNERS["independent_q"](env, share="roles").layout
    obs, _ = env.reset(seed=0, options={"init": zones})
    for t in range(len(cycle)):
        agents = list(env.possible_agents)
        flat = layout.agent_start + layout.flat(agents, obs, "obs", "observations")
        np.testing.assert_array_equal(flat, rows[t * n_legs : (t + 1) * n_legs])
        step = dict(zip(agents, actions[t * n_legs : (t + 1) * n_legs].tolist(), strict=True))
        obs, *_ = env.step(step)
    assert (
        layout.flat(agents, obs, "obs", "observations").tolist()
        == (rows[:n_legs] - layout.agent_start).tolist()
    )  # round the cycle, back at its start


def test_counting_visits_changes_no_learned_bit_and_counts_every_update():
    name = "hysteretic_q"
    counting = seeds_at_optimum.counting_visits(LEARNERS[name])
    plain = learn_seeds(name, "Kafka", [4, 9], steps=205, share="roles")
    counted = learn_seeds(counting, "Kafka", [4, 9], steps=205, share="roles")
    for want, got in zip(plain, counted, strict=True):
        assert want.arrays.keys() == got.arrays.keys() - {"visits"}
        for key, array in want.arrays.items():
            assert got.arrays[key].tobytes() == array.tobytes()
        assert got.arrays["visits"].sum() == 205 * 6
    assert seeds_at_optimum.counting_visits(LEARNERS[name]) is counting


def test_seeds_at_optimum_smoke(tmp_path):
    section = run(seeds_at_optimum, tmp_path, seeds=5)
    assert section.id == seeds_at_optimum.ID and section.title == seeds_at_optimum.TITLE
    rows = section.results["rows"]
    learners = list(TABULAR_LEARNERS) + list(seeds_at_optimum.TUNED)
    assert [(r["variant"], r["learner"]) for r in rows] == [
        *(("Kafka", n) for n in learners),
        *(("Cruse", n) for n in TABULAR_LEARNERS),
    ]
    for r in rows:
        assert r["seeds"] == 5 and 0 <= r["at_optimum"] <= 5
        assert r["share"] == r["at_optimum"] / 5
        assert r["share_low"] <= r["share"] <= r["share_high"]
        assert r["optimal_untried"] <= r["at_optimum"]
        assert r["mean_ratio"] <= 1 + 1e-9
    for r in rows:  # shared tables cannot be optimal from Cruse's mirror-symmetric starts
        assert r["variant"] != "Cruse" or r["at_optimum"] == 0
    assert section.files == list(seeds_at_optimum.FILES.values())
    for name in section.files:
        assert (tmp_path / name).stat().st_size > 0
    assert (tmp_path / "seeds_at_optimum.png").read_bytes()[:4] == b"\x89PNG"
    with open(tmp_path / "seeds_at_optimum.csv") as file:
        table = list(csv.DictReader(file))
    assert [float(row["share"]) for row in table] == [r["share"] for r in rows]
    json.dumps(section.results, allow_nan=False)
    best = section.results["best"]
    assert best["share"] == max(r["share"] for r in rows if r["variant"] == "Kafka")


def test_the_tuned_hysteretic_learner_is_optimal_in_more_seeds_than_the_paper_setting():
    rows = [
        seeds_at_optimum.summary(
            "Kafka", name, options, seeds_at_optimum.measure("Kafka", name, options, 0, 40, 3000)
        )
        for name, options in [
            ("cooperative_q", {}),
            ("hysteretic_q", seeds_at_optimum.TUNED["hysteretic_q"]),
        ]
    ]
    cooperative, tuned = rows
    assert tuned["at_optimum"] >= 36 and cooperative["at_optimum"] <= 6
    assert tuned["tried_share"] == 1.0


def test_body_seeds_smoke(tmp_path):
    section = run(body_seeds, tmp_path)
    assert section.id == body_seeds.ID
    rows = section.results["rows"]
    assert [r["learner"] for r in rows] == list(TABULAR_LEARNERS)
    for r in rows:
        assert r["seeds"] == body_seeds.BUDGETS["smoke"].seeds
        assert r["body_low"] <= r["body_ratio"] <= r["body_high"] <= 1
        assert r["learn_cpu"] > 0
    assert 0.5 < section.results["tripod"]["body_ratio"] <= 1.0
    assert (tmp_path / "body_seeds.png").read_bytes()[:4] == b"\x89PNG"
    assert len(section.claims) == 1
    json.dumps(section.results, allow_nan=False)
