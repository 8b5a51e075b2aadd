"""The throughput benchmark's machinery on tiny budgets (its timings are not tested: they are
figures of the machine, measured by ``hexapod throughput``)."""

import json

import pettingzoo.test as pzt

from benchmarks.throughput import body_rows, continuous_rows, kinematic_rows, report
from hexapod_envs import kafka_v0


def test_dict_floor_env_is_a_valid_parallel_env():
    floor = kinematic_rows.DictFloorEnv(kafka_v0.parallel_env(), max_cycles=10)
    pzt.parallel_api_test(floor, num_cycles=20)


def test_rows_table_and_json(tmp_path):
    rows = [
        *kinematic_rows.parallel_env_rows(steps=50, repeats=1, seed=0),
        *kinematic_rows.batch_env_rows(num_envs=16, steps=3, repeats=1, seed=0),
        kinematic_rows.ga_fitness_row(population=2, repeats=1, seed=0),
        *kinematic_rows.memory_rows(),
    ]
    for row in rows:
        assert row.value > 0
        if row.floor is not None:
            assert row.ratio == row.value / row.floor
    memory = [r for r in rows if r.figure.startswith("compiled tables")]
    assert len(memory) == 2 and all(r.passed for r in memory)  # the tables fit in cache
    text = report.table(rows)
    assert text.count("\n") == len(rows) + 1 and "dict-API floor" in text
    report.write_json(rows, tmp_path / "t.json")
    saved = json.loads((tmp_path / "t.json").read_text())["rows"]
    assert [r["figure"] for r in saved] == [r.figure for r in rows]


def test_physics_rows_on_tiny_budgets():
    rows = [*body_rows.env_rows(steps=12, repeats=1), *body_rows.agreement_rows(pairs=6)]
    learned = body_rows.learn_seeds_row(seeds=2, steps=10)
    assert learned.value > 0 and learned.figure.endswith("2 seeds batched (from 10 steps)")
    assert [r.figure for r in rows[:2]] == [
        "physics env, KafkaPhysics (3 pairs), random actions, one thread",
        "physics env, KafkaPhysics (3 pairs), random actions, one thread, vs its robot without "
        "the env",
    ]
    assert rows[1].value > 0 and rows[1].ratio == rows[1].value / rows[1].floor
    falls = [r for r in rows if r.figure.endswith("fall_agreement")]
    assert len(falls) == 2 and all(0 <= r.value <= 1 and 0 <= r.floor <= 1 for r in falls)


def test_continuous_rows_on_tiny_budgets():
    face = continuous_rows.face_ratio_row(steps=12, repeats=1)
    assert face.value > 0 and face.ratio == face.value / face.floor
    assert face.passed == (face.ratio >= 0.8)
    skipped = []
    rows = continuous_rows.simulated_time_rows(steps=12, repeats=1, say=skipped.append)
    assert len(rows) + len(skipped) == 2
    for row in rows:
        assert row.unit == "simulated s/s" and row.value > 0 and row.floor > 0
    assert all(line.startswith("skipped: the ") for line in skipped)
