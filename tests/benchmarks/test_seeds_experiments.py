"""The experiments "seeds at the optimum" (run in-process at its smoke budget against the experiment
contract, benchmarks/reproduce/experiment.py) and "the body at full seeds" (the physics
experiment's runs on the body, read from the session's smoke reproduction): their jobs, tables,
figures and numbers; the tripod's cells and the visit counts they rest on."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest
from smoke import SMOKE_SEED

from agents.batched import learn_seeds
from agents.registry import LEARNERS, TABULAR_LEARNERS
from benchmarks.reproduce import kafka, scoring
from benchmarks.reproduce.experiment import Context, Section
from benchmarks.reproduce.experiments import EXPERIMENTS, body_seeds, physics, seeds_at_optimum
from benchmarks.sweep.runner import run_seeds
from hexapod_envs import cruse_v0, kafka_physics_v0, kafka_v0


def run(module, tmp_path, seeds=None) -> Section:
    context = Context(tmp_path, 0, seeds, "smoke", module.BUDGETS["smoke"])
    jobs = module.jobs(context)
    assert all(job.cost > 0 for job in jobs)
    return module.finish([job() for job in jobs], context, {})


def test_the_budgets_are_the_contracts():
    for module in (seeds_at_optimum, body_seeds):
        assert set(module.BUDGETS) == {"full", "quick", "smoke"} and module.OPT_IN is False
    assert seeds_at_optimum.NEEDS == ()
    assert seeds_at_optimum.BUDGETS["full"] == seeds_at_optimum.Budget(seeds=200, steps=3000)
    # the body is learned once, by the physics experiment: 20 seeds in full, none in quick
    assert body_seeds.NEEDS == ("physics",) and EXPERIMENTS.index(physics) < EXPERIMENTS.index(
        body_seeds
    )
    assert all(
        body_seeds.jobs(Context(None, 0, None, e, b)) == [] for e, b in body_seeds.BUDGETS.items()
    )
    full, quick = physics.BUDGETS["full"], physics.BUDGETS["quick"]
    assert (full.seeds, full.steps, quick.seeds) == (20, 3000, 0)
    labels = [job.label for job in physics.jobs(Context(None, 0, None, "quick", quick))]
    assert not any("learned on the body" in label for label in labels)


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


def read_csv(path) -> list[dict[str, str]]:
    with path.open(newline="") as file:
        return list(csv.DictReader(file))


def test_body_seeds_are_the_physics_runs_on_the_body(smoke_reproduction):
    out = smoke_reproduction[0]
    results = json.loads((out / "results.json").read_text())
    found, physics_found = results[body_seeds.ID], results[physics.ID]
    seeds = results["config"]["budgets"][physics.ID]["seeds"]
    rows = found["rows"]
    assert [r["learner"] for r in rows] == list(TABULAR_LEARNERS)
    lines = {ln["learner"]: ln for ln in physics_found["lines"] if ln["learned_on"] == "body"}
    runs = [r for r in read_csv(out / "physics_runs.csv") if r["learned_on"] == "the body"]
    for r in rows:  # the physics experiment's figures, not a second learning of them
        line = lines[r["learner"]]
        assert r["seeds"] == line["seeds"] == seeds
        ratio = line["body"]["return_ratio"]
        assert (r["body_ratio"], r["body_low"], r["body_high"]) == (
            ratio["mean"],
            ratio["low"],
            ratio["high"],
        )
        assert r["body_speed"] == line["body"]["speed"]["mean"]
        assert r["model_ratio"] == line["model"]["return_ratio"]["mean"]
        mine = [float(run["return_ratio_model"]) for run in runs if run["learner"] == r["learner"]]
        assert r["at_optimum"] == sum(x >= 1 - seeds_at_optimum.TOLERANCE for x in mine)
        assert (r["share_low"], r["share_high"]) == pytest.approx(
            seeds_at_optimum.wilson(r["at_optimum"], seeds)
        )
    tripod = physics_found["tripods"][0]["body"]
    assert found["tripod"] == {"body_ratio": tripod["return_ratio"], "body_speed": tripod["speed"]}
    table = read_csv(out / body_seeds.FILES["csv"])
    assert [int(t["at_optimum"]) for t in table] == [r["at_optimum"] for r in rows]
    assert (out / body_seeds.FILES["figure"]).read_bytes()[:4] == b"\x89PNG"
    report = (out / "report.md").read_text()  # one claim row for the body, the physics one's
    assert "learned in one batch; means and 95% bootstrap intervals" in report
    assert "CPU s" not in report  # timing is no result: a seed's files are the same in every run
    assert not any("cpu" in key for r in rows for key in r)
    assert report.count("learned on the body (") == 1
    assert f"learned on the body ({seeds} seeds per tabular learner)" in report


def test_the_body_runs_have_the_baselines_learner_seeds(smoke_reproduction):
    out = smoke_reproduction[0]
    budget = json.loads((out / "results.json").read_text())["config"]["budgets"][physics.ID]
    name = "cooperative_q"
    runs = [
        r
        for r in read_csv(out / "physics_runs.csv")
        if r["learned_on"] == "the body" and r["learner"] == name
    ]
    seeds = [int(r["seed"]) for r in runs]
    assert seeds == list(range(SMOKE_SEED, SMOKE_SEED + budget["seeds"]))
    learners = learn_seeds(
        name,
        kafka_physics_v0.parallel_env(),
        [run_seeds(s)[0] for s in seeds],
        steps=budget["steps"],
        **kafka.hyperparameters(),
    )
    controllers = [learner.greedy_controller() for learner in learners]
    scores = scoring.score(kafka_v0.parallel_env().model, controllers, 10, budget["body_steps"])
    assert [s["return_ratio"] for s in scores] == pytest.approx(
        [float(r["return_ratio_model"]) for r in runs]
    )
