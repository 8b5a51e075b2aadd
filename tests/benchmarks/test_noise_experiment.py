"""The training protocols under action failures as a reproduction experiment: its smoke budget
run in-process, its traps and visits, random starts as the protocol's option, its files."""

from __future__ import annotations

from dataclasses import asdict, replace

import numpy as np
import pytest
from sections import checked_table

from agents.controller import LookupTableController
from agents.layout import TableLayout
from agents.registry import LEARNERS
from benchmarks.reproduce.experiment import Context
from benchmarks.reproduce.experiments import noise
from benchmarks.reproduce.kafka import LEARNER_OPTIONS, START
from benchmarks.reproduce.kafka_run import ZoneRecorder
from hexapod_envs import analysis

PNG = b"\x89PNG\r\n\x1a\n"
SEED = 2


@pytest.fixture(scope="module")
def ran(tmp_path_factory):
    ctx = Context(tmp_path_factory.mktemp("noise"), SEED, None, "smoke", noise.BUDGETS["smoke"])
    results = [job() for job in noise.jobs(ctx)]
    return ctx, results, noise.finish(results, ctx, {})


def constant_controller(env, action: int) -> LookupTableController:
    layout = TableLayout.from_env(env, share="roles")
    return LookupTableController(
        layout,
        {key: np.full(layout.table_shape(key)[0], action) for key in layout.tables},
    )


def test_the_full_budget_measures_ten_seeds_and_the_protocol_comes_last():
    assert noise.BUDGETS["full"].seeds >= 10
    last = noise.PROTOCOLS[-1]
    assert last.random_starts and last.long
    assert last.reset_options == {"init": "random"}
    assert noise.PROTOCOLS[0].reset_options is None and not noise.PROTOCOLS[0].long


def test_every_protocol_is_scored_against_the_optimum_with_failures(ran):
    ctx, results, section = ran
    model = noise.noisy_env().model
    gain = analysis.optimal_gain(model)
    assert len(results) == len(noise.PROTOCOLS)
    for protocol, runs in zip(noise.PROTOCOLS, results, strict=True):
        assert len(runs) == ctx.budget.seeds
        for run in runs:
            assert run["steps"] == protocol.steps(ctx.budget)
            assert run["optimal_gain"] == pytest.approx(gain)
            assert run["speed_ratio"] == pytest.approx(run["reward_rate"] / gain)
            assert 0 <= run["traps"] <= model.n_states
            if run["standstill"] > 0:
                assert run["traps"] > 0  # standing still for good is standing in a trap
    rows = section.results["protocols"]
    assert [row["protocol"] for row in rows] == [p.name for p in noise.PROTOCOLS]
    ratios = [[run["speed_ratio"] for run in runs] for runs in results]
    assert [row["ratio_mean"] for row in rows] == pytest.approx([np.mean(r) for r in ratios])
    assert [row["seeds_at_target"] for row in rows] == [
        sum(x >= noise.TARGET for x in r) for r in ratios
    ]
    assert section.results["holds_target"] is (rows[-1]["ratio_mean"] >= noise.TARGET)


def test_traps_are_the_states_where_every_leg_stays():
    env = noise.noisy_env()
    model = env.model
    stays, moves = constant_controller(env, 0), constant_controller(env, 1)
    assert (model.stay_action == 0).all()  # the cyclic basis: 0 stays, 1 moves on
    trapped = noise.traps(model, [stays, moves])
    assert trapped[0].all() and not trapped[1].any()


def test_visits_count_every_training_step_from_the_start(ran):
    env = noise.noisy_env()
    model = env.model
    learner = LEARNERS[noise.LEARNER](env, seed=0, **LEARNER_OPTIONS)
    recorder = ZoneRecorder()
    learner.learn(env, steps=50, callbacks=[recorder])
    counts = noise.visits(model, recorder)
    assert counts.sum() == 50
    start = model.encode_state(model.parse_init(START, "init"))
    assert counts[start] >= 50 // int(env.max_cycles)  # every episode starts there
    _, results, _ = ran
    for run in results[0]:
        assert 1 <= run["visited_states"] <= model.n_states
        assert run["unvisited_traps"] <= run["traps"]


def test_random_starts_start_episodes_all_over_the_state_space():
    env = noise.noisy_env()
    length = int(env.max_cycles)
    starts = {}
    for protocol in noise.PROTOCOLS[:2]:
        learner = LEARNERS[noise.LEARNER](env, seed=0, **LEARNER_OPTIONS)
        recorder = ZoneRecorder()
        learner.learn(env, steps=20 * length, reset_options=protocol.reset_options,
                      callbacks=[recorder])  # fmt: skip
        starts[protocol.random_starts] = {tuple(z) for z in recorder.zones[::length]}
    assert len(starts[False]) == 1
    assert len(starts[True]) >= 15


def test_batched_and_recorded_training_are_the_same_learners():
    budget = replace(noise.BUDGETS["smoke"], long_steps=noise.BUDGETS["smoke"].paper_steps)
    for random_starts in (False, True):
        recorded = noise.Protocol("recorded", random_starts, long=False)
        batched = noise.Protocol("batched", random_starts, long=True)
        a = noise.train(asdict(recorded), asdict(budget), [0, 1, 2])
        b = noise.train(asdict(batched), asdict(budget), [0, 1, 2])
        assert [{k: v for k, v in run.items() if k in b[0]} for run in a] == b


def test_files_and_section(ran):
    ctx, results, section = ran
    table = checked_table(noise, ctx, section)
    assert len(table) == len(noise.PROTOCOLS) * ctx.budget.seeds
    assert float(table[0]["speed_ratio"]) == results[0][0]["speed_ratio"]
    lines = (ctx.out / noise.FILES["markdown"]).read_text().splitlines()
    assert len(lines) == 2 + len(noise.PROTOCOLS)
    assert (ctx.out / noise.FILES["figure"]).read_bytes().startswith(PNG)
    [claim] = section.claims
    assert f"{section.results['protocols'][-1]['ratio_mean']:.3f}" in claim.here
