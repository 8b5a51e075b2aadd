"""The sweep machinery in process: the grid, run keys, the results file, one run, batches of runs
over seeds (the same rows as one run at a time, resumed seed by seed), executors, the report's
aggregation."""

from __future__ import annotations

import itertools
import json
import math
import os
import subprocess
import sys
import tracemalloc
from dataclasses import asdict, replace

import numpy as np
import pytest

from agents.controller import tripod_controller
from benchmarks.cli import main
from benchmarks.sweep import aggregate, runner
from benchmarks.sweep.executors import AHEAD, LocalExecutor, RunFailed, make_executor
from benchmarks.sweep.grid import RunSpec, Sweep, expand, parse_value, read_toml, sweep_from
from benchmarks.sweep.plugins import env_id, make_env, resolve_learner
from benchmarks.sweep.results import BadRow, ResultsWriter, make_row, read_results, read_rows
from hexapod_envs.field_docs import field_docs

TINY = {"eval_steps": 40, "eval_rollouts": 2, "curve_points": 10}


def tiny_sweep(**kwargs) -> Sweep:
    fields = {
        "algos": ["cooperative_q", "ga"],
        "env": "Kafka",
        "vary": {"p_fail": [0.0, 0.1], "coupling": ["full", "sparse"]},
        "n_seeds": 2,
        "episodes": 5,
        "generations": 2,
        **TINY,
    }
    return sweep_from(None, {**fields, **kwargs})


def spec(**kwargs) -> RunSpec:
    fields = {
        "algo": "cooperative_q",
        "env": "hexapod_envs/Kafka-v0",
        "env_options": {},
        "learner_options": {},
        "budget": {"episodes": 5},
        "seed": 0,
        **TINY,
    }
    return RunSpec(**{**fields, **kwargs})


# -- the grid --------------------------------------------------------------------------------------
def test_expand_is_the_full_product_seeds_outermost_with_one_budget_per_learner():
    specs = expand(tiny_sweep())
    assert len(specs) == 2 * 2 * 2 * 2
    assert len({s.key for s in specs}) == len(specs)
    assert [s.seed for s in specs] == [0] * 8 + [1] * 8
    variants = {json.dumps(s.env_options, sort_keys=True) for s in specs}
    assert len(variants) == 4
    assert all(s.env == "hexapod_envs/Kafka-v0" for s in specs)
    budgets = {s.algo: s.budget for s in specs}
    assert budgets == {"cooperative_q": {"episodes": 5}, "ga": {"generations": 2}}


def test_run_keys_hash_the_whole_spec_and_are_stable_across_processes():
    base = spec()
    for change in (
        {"seed": 1},
        {"algo": "independent_q"},
        {"env_options": {"p_fail": 0.1}},
        {"learner_options": {"gamma": 0.5}},
        {"budget": {"episodes": 6}},
        {"eval_steps": 41},
        {"eval_rollouts": 3},
        {"curve_points": 11},
    ):
        assert spec(**change).key != base.key, change
    assert RunSpec.from_dict(base.to_dict()) == base
    fresh = RunSpec.from_dict(base.to_dict())
    assert base == fresh and base.key == fresh.key  # base's key cached, fresh's not yet
    assert "key" not in base.to_dict() and asdict(base) == asdict(fresh)
    # keys as this spec version writes them: its results files resume
    assert base.key == "30bdc4503fa69165e6b6"
    toml = {
        "algos": ["ga"], "env": "Cruse", "seed": 7, "generations": 3,
        "vary": {"p_fail": [0.1], "coupling": ["sparse"]},
        "learner_options": {"ga": {"population_size": 10}},
    }  # fmt: skip
    assert next(iter(expand(sweep_from(toml)))).key == "b03fabed6220d8a464f3"
    code = (
        "from benchmarks.sweep.grid import RunSpec; import json, sys; "
        "print(RunSpec.from_dict(json.loads(sys.argv[1])).key)"
    )
    other = subprocess.run(
        [sys.executable, "-c", code, json.dumps(base.to_dict())],
        capture_output=True,
        text=True,
        check=True,
        env={**os.environ, "PYTHONHASHSEED": "123"},
    )
    assert other.stdout.strip() == base.key


def test_toml_then_flags_override_the_defaults(tmp_path):
    path = tmp_path / "sweep.toml"
    path.write_text(
        'algos = ["ga"]\nenv = "Cruse"\ngenerations = 3\nn_seeds = 4\n'
        "[vary]\np_fail = [0.0, 0.2]\nzones = [4]\n"
        "[learner_options.ga]\npopulation_size = 10\n"
    )
    sweep = sweep_from(read_toml(path), {"n_seeds": 2, "vary": {"p_fail": [0.5]}})
    assert sweep.algos == ["ga"] and sweep.env == "Cruse" and sweep.generations == 3
    assert sweep.n_seeds == 2
    assert sweep.vary == {"p_fail": [0.5], "zones": [4]}
    assert sweep.learner_options == {"ga": {"population_size": 10}}
    assert sweep.eval_steps == Sweep().eval_steps


def test_a_learner_grid_gives_a_run_per_value_and_zipped_options_vary_together(tmp_path):
    path = tmp_path / "sweep.toml"
    path.write_text(
        'algos = ["cooperative_q", "ga"]\nepisodes = 5\ngenerations = 2\nn_seeds = 2\n'
        "[vary]\np_fail = [0.0, 0.1]\n"
        '[[zipped]]\nn_pairs = [2, 3]\ninit = ["BCBC", "BCBCBC"]\n'
        '[learner_options.cooperative_q]\nshare = "roles"\n'
        "[grid.cooperative_q]\ngamma = [0.3, 0.9]\n"
    )
    runs = expand(sweep_from(read_toml(path)))
    specs = list(runs)
    assert len(runs) == len(specs) == 2 * 2 * 2 * (2 + 1)  # seeds x p_fail x zipped x settings
    assert len({s.key for s in specs}) == len(specs)
    pairs = {(s.env_options["n_pairs"], s.env_options["init"]) for s in specs}
    assert pairs == {(2, "BCBC"), (3, "BCBCBC")}
    for seed in (0, 1):
        settings = [s.learner_options for s in specs if s.seed == seed and s.algo != "ga"]
        assert sorted(o["gamma"] for o in settings) == [0.3] * 4 + [0.9] * 4
        assert all(o["share"] == "roles" for o in settings)
    ga = {"share": "roles", "target": None}  # its defaults, resolved
    assert all(s.learner_options == ga for s in specs if s.algo == "ga")
    assert all(s in runs for s in specs)
    first = specs[0]
    for other in (
        replace(first, seed=2),
        replace(first, learner_options={"gamma": 0.5, "share": "roles"}),
        replace(first, learner_options={"gamma": 0.3}),
        replace(first, env_options={**first.env_options, "n_pairs": 3}),  # a zipped pair split
        replace(first, env_options={**first.env_options, "p_fail": 0}),  # 0 is not 0.0 in a key
        replace(first, budget={"episodes": 6}),
    ):
        assert other not in runs, other


def test_flags_add_learner_options_to_the_tomls_option_by_option():
    toml = {
        "algos": ["cooperative_q", "independent_q"], "episodes": 5,
        "learner_options": {"cooperative_q": {"gamma": 0.9, "share": "roles"}},
    }  # fmt: skip
    flags = {
        "learner_options": {"*": {"initial_value": 1.0}},
        "grid": {"cooperative_q": {"gamma": [0.3, 0.5]}},
    }
    sweep = sweep_from(toml, flags)
    assert sweep.learner_options == {
        "cooperative_q": {"share": "roles", "initial_value": 1.0},
        "independent_q": {"initial_value": 1.0},
    }
    assert sweep.grid == {"cooperative_q": {"gamma": [0.3, 0.5]}}
    assert len(expand(sweep)) == 3
    with pytest.raises(ValueError, match=r"grid.cooperative_q: \['gamma'\] also in learner_opt"):
        sweep_from({**toml, "grid": {"cooperative_q": {"gamma": [0.3]}}})  # one file, both tables


def test_the_runs_of_ten_million_seeds_are_made_as_they_are_iterated():
    tracemalloc.start()
    try:
        runs = expand(tiny_sweep(n_seeds=10_000_000))
        first = list(itertools.islice(runs, 3))
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert len(runs) == 10_000_000 * 4 * 2 and peak < 20e6
    assert [s.seed for s in first] == [0, 0, 0]
    assert replace(first[0], seed=9_999_999) in runs and replace(first[0], seed=10**7) not in runs


@pytest.mark.parametrize(
    ("fields", "message"),
    [
        ({"zipped": [{"n_pairs": [2, 3], "init": ["BCBC"]}]}, "zipped.0.: the value lists differ"),
        ({"zipped": [{"p_fail": [0.1]}]}, r"zipped\[0\]\.p_fail: also in vary"),
        ({"zipped": {"n_pairs": [2]}}, "zipped: expected a list of tables"),
        ({"grid": {"ga": {"elitism": 2}}}, "grid.ga.elitism: expected a non-empty list"),
        ({"grid": {"ga": {"elitism": [1, 1]}}}, "grid.ga.elitism: a value is listed twice"),
        ({"grid": {"nope": {"gamma": [0.5]}}}, "grid: options for"),
        ({"algos": []}, "algos"),
        ({"algos": ["ga", "ga"]}, "algos"),
        ({"env": 3}, "env"),
        ({"vary": {"p_fail": []}}, "vary.p_fail"),
        ({"vary": {"p_fail": 0.1}}, "vary.p_fail"),
        ({"vary": {"p_fail": [0.1, 0.1]}}, "vary.p_fail"),
        ({"vary": {"p_fail": [math.nan]}}, "vary.p_fail"),
        ({"learner_options": {"ga": {"seed": {1, 2}}}}, "learner_options.ga"),
        ({"seed": -1}, "seed"),
        ({"n_seeds": 0}, "n_seeds"),
        ({"n_seeds": True}, "n_seeds"),
        ({"episodes": 0}, "episodes"),
        ({"eval_steps": 1.5}, "eval_steps"),
        ({"episodes": None, "generations": None}, "budget"),
        ({"learner_options": {"independent_q": {}}}, "learner_options"),
        ({"learner_options": {"ga": 3}}, "learner_options"),
        ({"colour": "red"}, "unknown key"),
    ],
)
def test_bad_sweep_fields_are_value_errors_naming_the_field(fields, message):
    with pytest.raises(ValueError, match=message):
        tiny_sweep(**fields)


def test_budgets_a_learner_cannot_take_or_cannot_choose_between_are_errors():
    with pytest.raises(ValueError, match="budget: learner 'ga'"):
        expand(tiny_sweep(generations=None))
    with pytest.raises(ValueError, match="budget: learner 'cooperative_q'"):
        expand(tiny_sweep(steps=100))


def test_bad_toml_names_the_file(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text("algos = [ga\n")
    with pytest.raises(ValueError, match=r"bad\.toml: not valid TOML"):
        read_toml(path)
    with pytest.raises(FileNotFoundError, match=r"missing\.toml"):
        read_toml(tmp_path / "missing.toml")


def test_values_parse_as_json_or_stay_strings():
    assert parse_value("0.1") == 0.1 and parse_value("4") == 4 and parse_value("true") is True
    assert parse_value('{"L2": "stuck"}') == {"L2": "stuck"}
    assert parse_value("sparse") == "sparse" and parse_value("BCBCBC") == "BCBCBC"


def test_field_docs_cover_every_sweep_field():
    docs = field_docs(Sweep)
    assert set(docs) == set(Sweep.__dataclass_fields__)
    assert all(len(doc) > 10 for doc in docs.values())


# -- plug-ins --------------------------------------------------------------------------------------
def test_learners_and_envs_resolve_by_name_or_module_path():
    from agents.q_learning import CooperativeQ

    assert resolve_learner("cooperative_q") is CooperativeQ
    assert resolve_learner("agents.q_learning:CooperativeQ") is CooperativeQ
    assert env_id("Cruse") == "hexapod_envs/Cruse-v0"
    assert env_id("KafkaPhysics") == "hexapod_envs/KafkaPhysics-v0"  # a short name of ours
    assert env_id("hexapod_envs.kafka_v0:hexapod_envs/Kafka-v0").endswith("Kafka-v0")
    for bad, message in (
        ("nope", "not in the registry"),
        ("agents.q_learning:Nope", "no class"),
        ("no_such_module:X", "cannot import"),
    ):
        with pytest.raises(ValueError, match=message):
            resolve_learner(bad)
    with pytest.raises(ValueError, match="not a preset"):
        env_id("Nope")
    with pytest.raises(ValueError, match="p_fail"):
        make_env("Kafka", {"p_fail": 2})
    with pytest.raises(ValueError, match="unknown option"):
        make_env("Kafka", {"colour": "red"})


# -- the results file ------------------------------------------------------------------------------
def row(name: str, value: float = 1.0) -> dict:
    """The row of the run called ``name`` (one letter: the seed a = 0, b = 1, ...)."""
    curve = {"x_label": "episode", "y_label": "return", "x": [], "y": []}
    run = spec(seed=ord(name) - ord("a"))
    return make_row(run.key, run.to_dict(), {"speed": value}, curve, {"train_s": 0.0})


def key(name: str) -> str:
    return row(name)["key"]


def names(rows) -> list[str]:
    """The names (:func:`row`) of rows, in order."""
    return [chr(ord("a") + r["spec"]["seed"]) for r in rows]


def test_results_append_read_and_never_duplicate(tmp_path):
    path = tmp_path / "sub" / "results.jsonl"
    with ResultsWriter(path) as writer:
        assert writer.append(row("a")) and writer.append(row("b"))
        assert not writer.append(row("a", 2.0))
    with ResultsWriter(path) as writer:
        assert writer.keys == {key("a"), key("b")}
        assert not writer.append(row("b", 3.0))
        assert writer.append(row("c"))
    assert names(read_rows(path)) == ["a", "b", "c"]
    assert [r["metrics"]["speed"] for r in read_rows(path)] == [1.0, 1.0, 1.0]


def test_a_torn_last_line_is_ignored_then_cut_off(tmp_path):
    path = tmp_path / "results.jsonl"
    with ResultsWriter(path) as writer:
        writer.append(row("a"))
    whole = path.read_bytes()
    path.write_bytes(whole + json.dumps(row("b")).encode()[:30])  # killed mid-write
    assert names(read_rows(path)) == ["a"]
    with ResultsWriter(path) as writer:
        assert writer.keys == {key("a")}
        writer.append(row("b"))
    assert names(read_rows(path)) == ["a", "b"]
    assert path.read_bytes().count(b"\n") == 2


@pytest.mark.parametrize(
    ("line", "reason"),
    [
        (b"not json", "not JSON"),
        (b"[" * 100_000 + b"]" * 100_000, "not JSON: nested more than 64 deep"),
        (b'{"key": ' + b"7" * 5000 + b"}", "not JSON: Exceeds the limit"),
        (b"", "a blank line"),
        (b'{"some": "json"}', "not of format 'hexapod-gaits/sweep-result' version 1"),
        (json.dumps({**row("x"), "spec": None}).encode(), "spec: expected a table"),
        (json.dumps({**row("x"), "metrics": {"speed": "fast"}}).encode(), "metrics.speed"),
        (json.dumps({**row("x"), "curve": {**row("x")["curve"], "x": [1]}}).encode(), "curve: 1"),
    ],
)
def test_a_bad_row_is_an_error_naming_the_line_or_is_skipped_and_listed(tmp_path, line, reason):
    path = tmp_path / "results.jsonl"
    path.write_bytes(
        b"\n".join([json.dumps(row("a")).encode(), line, json.dumps(row("b")).encode(), b""])
    )
    with pytest.raises(BadRow, match=rf"results.jsonl:2: not a results row \({reason}"):
        read_rows(path)
    with pytest.raises(BadRow, match=r"results\.jsonl:2"):
        ResultsWriter(path).__enter__()
    bad = []
    assert names(read_rows(path, skip_bad=True, bad=bad)) == ["a", "b"]
    assert bad == [f"{path}:2 ({reason}" + bad[0].partition(reason)[2]]
    with ResultsWriter(path, skip_bad=True) as writer:
        assert writer.keys == {key("a"), key("b")} and len(writer.bad) == 1
    with pytest.raises(FileNotFoundError, match="no such results file"):
        read_rows(tmp_path / "missing.jsonl")


def test_results_of_several_files_and_run_files_count_each_run_once(tmp_path):
    (tmp_path / "a.jsonl").write_text(json.dumps(row("a")) + "\n" + json.dumps(row("b")) + "\n")
    (tmp_path / "runs" / "x").mkdir(parents=True)
    (tmp_path / "runs" / "x" / "run.json").write_text(json.dumps(row("c"), indent=1))
    (tmp_path / "runs" / "again.jsonl").write_text(
        json.dumps(row("b")) + "\n" + json.dumps(row("a", 2.0)) + "\n"
    )
    read = read_results([tmp_path / "a.jsonl", tmp_path / "runs"])
    assert names(read.rows) == ["a", "b", "c"]
    assert read.duplicates == 2 and read.differing == 1 and len(read.files) == 3
    (tmp_path / "empty").mkdir()
    with pytest.raises(FileNotFoundError, match=r"holds no run\.json"):
        read_results([tmp_path / "empty"])
    (tmp_path / "runs" / "x" / "run.json").write_text(json.dumps({**row("c"), "spec": 5}))
    with pytest.raises(BadRow, match=r"run.json: not a results row \(spec: expected a table"):
        read_results([tmp_path / "runs"])


def test_one_writer_at_a_time(tmp_path):
    path = tmp_path / "results.jsonl"
    with ResultsWriter(path), pytest.raises(RuntimeError, match="another sweep"):
        ResultsWriter(path).__enter__()
    with ResultsWriter(path) as writer:  # released on exit
        writer.append(row("a"))


def test_rows_refuse_nan(tmp_path):
    with ResultsWriter(tmp_path / "r.jsonl") as writer, pytest.raises(ValueError):
        writer.append(row("a", math.nan))


# -- one run ---------------------------------------------------------------------------------------
def test_the_tripod_scores_the_reference_figures_on_kafka():
    env = make_env("Kafka", {})
    seeds = runner.run_seeds(0)[1]
    metrics = runner.evaluate(spec(eval_steps=200), tripod_controller(env), seeds)
    assert metrics["greedy_return"] == pytest.approx(60.0)
    assert metrics["optimal_return"] == pytest.approx(60.0)
    assert metrics["return_ratio"] == pytest.approx(1.0)
    assert metrics["speed"] == pytest.approx(6.0)
    assert metrics["reward_rate"] == pytest.approx(6.0)
    assert metrics["optimal_gain"] == pytest.approx(6.0)
    assert metrics["speed_ratio"] == pytest.approx(1.0)
    assert metrics["fall_rate"] == 0.0


def test_speed_counts_distance_and_the_ratio_counts_falls():
    env = make_env("Kafka", {"fall_penalty": 0.0})
    metrics = runner.evaluate(
        spec(env_options={"fall_penalty": 0.0}), tripod_controller(env), runner.run_seeds(0)[1]
    )
    assert metrics["optimal_gain"] == pytest.approx(8.0)  # the falling gait (docs/design.md §7)
    assert metrics["speed_ratio"] == pytest.approx(6.0 / 8.0)


def test_the_optimum_is_missing_only_past_the_exact_solver():
    assert runner.optimum_missing("Kafka", {}) is None
    assert runner.optimum_missing("Kafka", {"n_pairs": 4, "init": "BCBCBCBC"}) is None
    why = runner.optimum_missing("HexapodGait", {"n_pairs": 5, "zones": 4})
    assert why.startswith("no exact optimum: this variant has 1048576 joint states")
    assert runner.optimum("HexapodGait", '{"n_pairs": 5, "zones": 4}') == (None, None, None)


def test_a_run_is_deterministic_and_records_its_curve():
    first, second = (
        runner.run(spec(budget={"episodes": 25})),
        runner.run(spec(budget={"episodes": 25})),
    )
    assert first["key"] == spec(budget={"episodes": 25}).key
    assert first["metrics"] == second["metrics"] and first["curve"] == second["curve"]
    curve = first["curve"]
    assert curve["x_label"] == "episode" and len(curve["x"]) == 10 and curve["x"][-1] == 25
    other = runner.run(spec(budget={"episodes": 25}, seed=1))
    assert other["curve"] != first["curve"]


def test_the_ga_curve_is_its_best_fitness_per_generation():
    result = runner.run(spec(algo="ga", budget={"generations": 3}))
    curve = result["curve"]
    assert curve["x_label"] == "generation" and curve["x"] == [0, 1, 2, 3]
    assert np.all(np.diff(curve["y"]) >= 0)  # elitism: the best never drops


def test_curves_are_binned_by_means():
    class Recorder:
        def __init__(self) -> None:
            self.episode_return = list(range(1, 101))

    curve = runner.learning_curve(None, Recorder(), points=10)
    assert curve["x"] == [10, 20, 30, 40, 50, 60, 70, 80, 90, 100]
    assert curve["y"] == [5.5 + 10 * i for i in range(10)]


# -- batches over seeds ---------------------------------------------------------------------------
BATCH_GRID = [
    "--algo", "cooperative_q", "independent_q", "ga", "--env", "Kafka", "--vary",
    "terminate_on_fall", "false", "true", "--n-seeds", "3", "--episodes", "10", "--generations",
    "1", "--eval-steps", "20", "--eval-rollouts", "1", "--curve-points", "5",
]  # fmt: skip
"""18 runs: cooperative_q and independent_q whose episodes all last 10 steps batch (two groups of
3 seeds), the others (terminate_on_fall, the GA) do not."""


def sweep_rows(path) -> dict[str, dict]:
    """The rows of a results file by key, without their timing."""
    rows = read_rows(path)
    assert len({r["key"] for r in rows}) == len(rows)
    return {r["key"]: {f: v for f, v in r.items() if f != "timing"} for r in rows}


def test_plan_batches_the_runs_that_differ_only_in_their_seed_where_the_learner_batches():
    specs = expand(tiny_sweep(algos=["cooperative_q", "independent_q", "ga"], n_seeds=7))
    tasks = runner.plan(specs, workers=2, batch_size=3)
    assert sorted(s.key for task in tasks for s in task) == sorted(s.key for s in specs)
    position = {s.key: i for i, s in enumerate(specs)}
    assert [position[task[0].key] for task in tasks] == sorted(position[t[0].key] for t in tasks)
    batches = [task for task in tasks if len(task) > 1]
    groups = {(s.algo, json.dumps(s.env_options, sort_keys=True)) for b in batches for s in b}
    assert groups == {  # every variant of the Q-learners (noisy ones too), not the GA
        (algo, json.dumps({"coupling": coupling, "p_fail": p_fail}, sort_keys=True))
        for algo in ("cooperative_q", "independent_q")
        for coupling in ("full", "sparse")
        for p_fail in (0.0, 0.1)
    }
    assert sorted(len(b) for b in batches) == [2] * 16 + [3] * 8  # 7 seeds, at most 3 a batch
    for batch in batches:
        assert len({runner.seedless(s) for s in batch}) == 1
        seeds = [s.seed for s in batch]
        assert seeds == list(range(seeds[0], seeds[0] + len(seeds)))
    assert len(tasks) - len(batches) == 7 * 4  # the GA

    variant = {"coupling": "full", "p_fail": 0.0}
    group = [s for s in specs if s.algo == "cooperative_q" and s.env_options == variant][:5]
    assert [len(t) for t in runner.plan(group, workers=1)] == [5]
    assert [len(t) for t in runner.plan(group, workers=2)] == [2, 3]  # a batch per worker
    assert [len(t) for t in runner.plan(group, workers=8)] == [1] * 5
    assert [len(t) for t in runner.plan(group, workers=1, batch_size=2)] == [1, 2, 2]
    assert runner.plan([], workers=2) == []
    for bad in (0, 1.5, True):
        with pytest.raises(ValueError, match="batch_size"):
            runner.plan(group, batch_size=bad)


def test_a_stream_of_runs_is_planned_a_block_of_seeds_at_a_time(monkeypatch):
    monkeypatch.setattr(runner, "BLOCK_RUNS", 5)
    runs = expand(tiny_sweep(algos=["cooperative_q"], vary={"coupling": ["full", "sparse"]}))
    runs = expand(replace(runs.sweep, n_seeds=5))  # 2 runs a seed: blocks of 3 seeds
    tasks = list(runner.plan_stream(runs, workers=1))
    assert [[s.seed for s in task] for task in tasks] == [[0, 1, 2]] * 2 + [[3, 4]] * 2
    assert [len(t) for t in runner.plan_stream(runs, workers=1, batch_size=2)] == [2] * 4 + [1] * 2


@pytest.mark.parametrize(
    "fields",
    [
        {"budget": {"steps": 55}},  # the last episode is cut short
        {"algo": "distributed_q", "env": "hexapod_envs/Cruse-v0", "budget": {"steps": 120},
         "learner_options": {"share": "roles", "gamma": 0.8}},  # random starts
    ],
)  # fmt: skip
def test_a_batch_gives_the_rows_of_its_runs_apart_from_timing(fields):
    specs = [spec(seed=seed, **fields) for seed in (0, 3, 4)]
    assert all(runner.can_batch(s) for s in specs)
    rows = runner.run_batch([s.to_dict() for s in specs])
    assert len({row["timing"]["train_s"] for row in rows}) == 1  # the batch's share of each
    for s, row in zip(specs, rows, strict=True):
        want = runner.run(s)
        assert set(row["timing"]) == set(want["timing"]) == {"train_s", "eval_s"}
        assert {**row, "timing": None} == {**want, "timing": None}
    assert rows[0]["curve"] != rows[1]["curve"]
    assert runner.run_task([specs[0]])[0]["metrics"] == rows[0]["metrics"]


def test_a_batch_of_runs_that_differ_in_more_than_the_seed_or_do_not_batch_is_an_error():
    with pytest.raises(ValueError, match="differ only in their seed"):
        runner.run_batch([spec(seed=0), spec(seed=1, learner_options={"gamma": 0.5})])
    with pytest.raises(ValueError, match="differ only in their seed"):
        runner.run_batch([])
    assert runner.can_batch(spec(env_options={"p_fail": 0.1}))
    assert not runner.can_batch(spec(env_options={"terminate_on_fall": True}))
    with pytest.raises(ValueError, match="terminate_on_fall"):
        runner.run_batch([spec(seed=s, env_options={"terminate_on_fall": True}) for s in (0, 1)])
    assert not runner.can_batch(spec(algo="ga", budget={"generations": 1}))
    with pytest.raises(ValueError, match="learner"):
        runner.run_batch([spec(algo="ga", seed=s, budget={"generations": 1}) for s in (0, 1)])


def test_a_sweep_writes_the_same_rows_with_batches_as_without_and_resumes_seed_by_seed(
    tmp_path, monkeypatch, capsys
):
    monkeypatch.chdir(tmp_path)
    assert main(["sweep", *BATCH_GRID, "--results", "single.jsonl", "--no-batch"]) == 0
    assert "batched" not in capsys.readouterr().err
    assert main(["sweep", *BATCH_GRID, "--results", "batched.jsonl", "--workers", "2"]) == 0
    assert "6 of the 18 runs batched over seeds, in 2 tasks" in capsys.readouterr().err
    single = sweep_rows("single.jsonl")
    assert len(single) == 18 and sweep_rows("batched.jsonl") == single

    # a sweep killed after some runs of each group: the missing seeds of a group form one batch
    lines = (tmp_path / "single.jsonl").read_bytes().splitlines(keepends=True)
    rows = read_rows(tmp_path / "single.jsonl")
    kept = [
        line
        for line, row in zip(lines, rows, strict=True)
        if row["spec"]["seed"] == 0 or row["spec"]["algo"] == "ga"
    ]
    (tmp_path / "resumed.jsonl").write_bytes(b"".join(kept))
    assert main(["sweep", *BATCH_GRID, "--results", "resumed.jsonl", "--workers", "1"]) == 0
    err = capsys.readouterr().err
    assert f"{len(kept)} already in resumed.jsonl, {18 - len(kept)} to run" in err
    ran = 18 - len(kept)
    assert f"4 of the {ran} runs batched over seeds, in 2 tasks" in err  # seeds 1, 2 of 2 groups
    assert (tmp_path / "resumed.jsonl").read_bytes().startswith(b"".join(kept))
    assert sweep_rows("resumed.jsonl") == single


# -- executors ------------------------------------------------------------------------------------
def test_the_local_pool_gives_the_in_process_results_drawing_its_items_as_it_goes():
    specs = [spec(seed=s, budget={"episodes": 10}) for s in range(4)]
    drawn = []

    def items():
        for s in specs:
            drawn.append(s)
            yield s.to_dict()

    outcomes = LocalExecutor(1).map_unordered(runner.run, items())
    first = next(outcomes)
    assert len(drawn) == AHEAD  # one running, one waiting: not all four
    pooled = dict([first, *outcomes])
    for i, s in enumerate(specs):
        direct = runner.run(s)
        assert pooled[i]["key"] == s.key
        assert pooled[i]["metrics"] == direct["metrics"] and pooled[i]["curve"] == direct["curve"]


def test_a_failing_run_raises_run_failed_with_the_workers_traceback():
    with pytest.raises(RunFailed, match="math domain error") as failure:
        list(LocalExecutor(2).map_unordered(math.sqrt, [4.0, -1.0]))
    assert failure.value.index == 1


def test_executors_say_how_many_runs_they_run_at_once():
    assert LocalExecutor(3).workers == 3
    assert make_executor("ray", 5).workers == 5 and make_executor("ray").workers == 2


def test_bad_executor_settings():
    with pytest.raises(ValueError, match="executor"):
        make_executor("dask")
    with pytest.raises(ValueError, match="address"):
        make_executor("local", address="auto")
    with pytest.raises(ValueError, match="workers"):
        LocalExecutor(0)


# -- aggregation -----------------------------------------------------------------------------------
def fake_rows() -> list[dict]:
    rows = []
    for algo, base in (("a", 1.0), ("b", 10.0)):
        for seed in range(3):
            s = spec(algo=algo, seed=seed).to_dict()
            curve = {"x_label": "episode", "y_label": "return", "x": [1, 2], "y": [seed, base]}
            rows.append(make_row(f"{algo}{seed}", s, {"speed": base + seed}, curve, {}))
    return rows


def test_groups_are_summarised_over_their_seeds():
    runs = aggregate.runs_of(fake_rows())
    table = aggregate.summarise(runs, ["speed"], seed=0)
    assert [(r["algo"], r["n"]) for r in table] == [("a", 3), ("b", 3)]
    a = table[0]["speed"]
    assert a["mean"] == pytest.approx(2.0) and 1.0 <= a["low"] <= 2.0 <= a["high"] <= 3.0
    assert aggregate.summarise(runs, ["speed"], seed=0) == table  # seeded bootstrap
    csv_lines = aggregate.summary_csv(table, ["speed"]).splitlines()
    assert csv_lines[0].split(",")[-4:] == ["speed_mean", "speed_low", "speed_high", "speed_n"]
    assert len(csv_lines) == 3
    markdown = aggregate.summary_markdown(table, ["speed"])
    assert "| a | hexapod_envs/Kafka-v0 | default | episodes=5 | 3 | 2 [" in markdown
    curve = aggregate.mean_curve(aggregate.groups_of(runs)[runs[0].group], np.random.default_rng(0))
    assert curve["mean"].tolist() == [1.0, 1.0] and curve["n"] == 3
    assert "n/a" not in markdown


def test_a_summary_says_why_a_metric_is_missing():
    rows = [
        make_row(f"a{seed}", spec(seed=seed).to_dict(), {"speed": 1.0, "speed_ratio": None}, {}, {})
        for seed in range(2)
    ]
    table = aggregate.summarise(aggregate.runs_of(rows), ["speed", "speed_ratio"], seed=0)
    markdown = aggregate.summary_markdown(table, ["speed", "speed_ratio"])
    assert "| n/a |" in markdown and aggregate.NOT_AVAILABLE in markdown
    assert "exact solver" in aggregate.NOT_AVAILABLE


def test_a_seed_without_a_metric_is_counted_out_of_its_mean_and_said(tmp_path):
    values = [1.0, None, 3.0]
    rows = [
        make_row(s.key, s.to_dict(), {"speed": v} if v is not None else {}, {}, {})
        for s, v in ((spec(seed=seed), v) for seed, v in enumerate(values))
    ]
    rows[0]["metrics"]["greedy_return"] = None
    rows[2]["metrics"]["greedy_return"] = 5.0
    table = aggregate.summarise(aggregate.runs_of(rows), ["speed", "greedy_return"], seed=0)
    (row,) = table
    assert row["n"] == 3 and row["speed"]["n"] == 2 and row["greedy_return"]["n"] == 1
    assert row["speed"]["mean"] == 2.0
    markdown = aggregate.summary_markdown(table, ["speed", "greedy_return"])
    assert "2 [1, 3] (2 of 3 seeds)" in markdown and "5 [5, 5] (1 of 3 seeds)" in markdown
    assert aggregate.summary_csv(table, ["speed"]).splitlines()[1].endswith(",2")


def test_a_row_whose_key_is_not_its_specs_or_of_another_spec_version_is_bad(tmp_path):
    path = tmp_path / "results.jsonl"
    edited = row("a")
    edited["spec"]["seed"] = 2  # the key still says seed 0
    older = row("b")
    older["spec"]["spec_version"] = 1
    newer = row("c")
    newer["spec"]["spec_version"] = 3
    for bad, reason in ((edited, "is not the hash of the row's spec"), (older, "1 is not"),
                        (newer, "3 is not")):  # fmt: skip
        path.write_text(json.dumps(row("d")) + "\n" + json.dumps(bad) + "\n")
        with pytest.raises(BadRow, match=rf"results\.jsonl:2: .*{reason}"):
            read_rows(path)
        assert names(read_rows(path, skip_bad=True)) == ["d"]


# -- one run, one key ------------------------------------------------------------------------------
def test_a_run_has_one_key_however_its_options_are_spelled(tmp_path):
    """Defaults filled in, numbers of the parameter's type: the default gamma and gamma 0.9, c 1
    from the command line and c = 1.0 from TOML, are one run."""
    default = next(iter(expand(tiny_sweep(algos=["cooperative_q"], vary={}))))
    given = {"cooperative_q": {"gamma": 0.9, "initial_value": 0}}
    spelled = next(iter(expand(tiny_sweep(algos=["cooperative_q"], vary={},
                                          learner_options=given))))  # fmt: skip
    assert spelled.key == default.key and spelled.learner_options["initial_value"] == 0.0
    assert type(spelled.learner_options["initial_value"]) is float
    path = tmp_path / "s.toml"
    path.write_text("episodes = 5\n[learner_options.cooperative_q]\ninitial_value = 1.0\n")
    from_toml = next(iter(expand(sweep_from(read_toml(path)))))
    one = {"cooperative_q": {"initial_value": 1}}  # as --learner-option initial_value 1 gives it
    from_flags = next(iter(expand(sweep_from(None, {"episodes": 5, "learner_options": one}))))
    assert from_toml.key == from_flags.key
    runs = expand(tiny_sweep(algos=["cooperative_q"], vary={}, learner_options=given))
    assert default in runs  # a resumed sweep reuses the row of the other spelling


def test_the_options_are_checked_a_value_at_a_time_not_every_combination(monkeypatch):
    from benchmarks.commands import sweep as command

    values = list(range(1, 31))
    rates = [v / 100 for v in values]
    vary = {"max_cycles": values, "p_fail": rates, "slip_std": rates}
    runs = expand(sweep_from(None, {"episodes": 1, "vary": vary}))
    made = []
    real = command.make_env
    monkeypatch.setattr(command, "make_env", lambda env, options: made.append(options) or
                        real(env, options))  # fmt: skip
    command.check_options(runs)
    assert len(runs) == 27_000 and len(made) == 1 + 3 * 29
    seen = {(k, v) for options in made for k, v in options.items()}
    assert seen == {(k, v) for k, vs in runs.sweep.vary.items() for v in vs}


def test_a_full_disk_leaves_the_results_file_as_it_was(tmp_path, monkeypatch):
    import errno

    from benchmarks.sweep import results as module

    path = tmp_path / "r.jsonl"
    with ResultsWriter(path) as writer:
        writer.append(row("a"))
    before = path.read_bytes()
    real = os.write

    def full(fd, data):  # a part of the line goes, then the disk is full
        real(fd, data[:10])
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(module.os, "write", full)
    with ResultsWriter(path) as writer, pytest.raises(OSError, match=r"r\.jsonl: cannot write"):
        writer.append(row("b"))
    assert path.read_bytes() == before and writer.keys == {key("a")}


def test_the_sweeps_files_are_read_only_when_regular_and_within_their_bound(tmp_path, monkeypatch):
    from benchmarks.sweep import grid, results

    with pytest.raises(ValueError, match=r"^/dev/zero: not a regular file, expected a results"):
        read_rows("/dev/zero")
    with pytest.raises(ValueError, match=r"/dev/zero: not a regular file, expected a TOML sweep"):
        grid.read_toml("/dev/zero")
    big = tmp_path / "big.toml"
    big.write_text("x = 1\n" * 10)
    monkeypatch.setattr(grid, "MAX_TOML_BYTES", 59)
    with pytest.raises(ValueError, match=r"big.toml: 60 bytes, more than a TOML sweep file may"):
        grid.read_toml(big)
    rows = tmp_path / "r.jsonl"
    rows.write_text("\n" * 10)
    monkeypatch.setattr(results, "MAX_RESULTS_BYTES", 9)
    with pytest.raises(ValueError, match=r"r.jsonl: 10 bytes, more than a results file may"):
        read_rows(rows)
