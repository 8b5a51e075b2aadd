"""``hexapod reproduce`` end to end: the session's smoke reproduction (the real code path, through
the process pool), every file it writes, every experiment's numbers by id, and bad options; the
exact scoring against the sweep's rollouts; the plots' words, optima and scales."""

from __future__ import annotations

import csv
import json
import subprocess
import sys
from dataclasses import asdict
from pathlib import Path

import numpy as np
import pytest
from smoke import SMOKE_SEED

from agents.batched import learn_seeds
from agents.registry import LEARNERS, TABULAR_LEARNERS
from benchmarks.cli import main
from benchmarks.reproduce import baselines, body, physics, scoring
from benchmarks.reproduce import figure3 as figure3_module
from benchmarks.reproduce.experiments import EXPERIMENTS, figure3, figure5, select
from benchmarks.reproduce.experiments import baselines as baselines_experiment
from benchmarks.reproduce.gait_png import parse_gait
from benchmarks.reproduce.kafka import LEARNER_OPTIONS, STEPS, random_controller
from benchmarks.reproduce.kafka_run import LEARNER
from benchmarks.reproduce.physics_walks import settled
from benchmarks.reproduce.training import kafka_spec
from benchmarks.sweep import plots, runner
from benchmarks.sweep.aggregate import runs_of
from benchmarks.sweep.results import make_row
from benchmarks.sweep.runner import rollout
from hexapod_envs import THREE_ZONES, gait_diagram, kafka_physics_v0, kafka_v0
from hexapod_envs.analysis import best_return

PNG = b"\x89PNG\r\n\x1a\n"
SEED = SMOKE_SEED
RUN = select()
"""The experiments a reproduction runs without ``--with``: every one not opt-in."""


@pytest.fixture(scope="module")
def runs(smoke_reproduction) -> tuple[Path, str, str]:
    """The session's smoke reproduction: its folder, stdout and stderr."""
    return smoke_reproduction


@pytest.fixture(scope="module")
def results(runs) -> dict:
    return json.loads((runs[0] / "results.json").read_text())


def read_csv(path: Path) -> list[dict[str, str]]:
    with path.open(newline="") as file:
        return list(csv.DictReader(file))


def test_every_file_is_written_whole_and_pngs_are_pngs(runs, results):
    out, stdout, stderr = runs
    names = set(results["files"])
    assert names == {p.name for p in out.iterdir()}  # no temporary file left behind
    for name in names:
        data = (out / name).read_bytes()
        assert data, name
        assert data.startswith(PNG) == name.endswith(".png"), name
    assert "reproduce: 100%" in stderr  # the progress bar
    for module in RUN:  # the times table, an experiment a line
        assert f"\n{module.ID} " in stderr
    assert f"from {results['figure3']['reach_states']}/4096 initial conditions" in stdout


def test_results_hold_every_experiment_by_id_and_its_budget(results):
    ids = [module.ID for module in RUN]
    assert list(results) == ["format", "version", "config", *ids, "files"]
    config = results["config"]
    assert (config["effort"], config["seed"], config["seeds"], config["with"]) == (
        "smoke",
        SEED,
        None,
        [],
    )
    assert config["budgets"] == {m.ID: asdict(m.BUDGETS["smoke"]) for m in RUN}


def test_report_sets_every_figure_beside_the_papers_claim(runs, results):
    report = (runs[0] / "report.md").read_text()
    headings = [f"## {module.TITLE}\n" for module in RUN]
    headings += [f"## {figure5.FIGURE6_TITLE}\n", "## Files\n"]
    assert all(heading in report for heading in headings)
    where = [report.index(f"## {module.TITLE}\n") for module in RUN]
    assert where == sorted(where)  # the sections in the experiments' order
    assert "DESIGN" not in report and "issue" not in report.lower()
    quotes = [*figure3.QUOTES.values(), *figure5.QUOTES.values()]
    assert all(f'"{quote}' in report for quote in quotes)
    for image in [name for name in results["files"] if name.endswith(".png")]:
        assert f"]({image})" in report
    assert f"`hexapod reproduce --smoke --seed {SEED}`" in report
    assert f"{results['figure3']['reach_states']}/4096" in report


def test_figure3_numbers_and_files(runs, results):
    out, fig3 = runs[0], results["figure3"]
    assert fig3["joint_states"] == 4096
    assert fig3["symmetry_bound_states"] == 4032 and fig3["symmetry_bound"] == 4032 / 4096
    assert 1 <= fig3["generations"] <= 10  # the smoke effort's cap
    assert 0 <= fig3["reach_states"] <= 4032
    assert fig3["reach_states"] == round(fig3["reach_fraction"] * 4096)
    assert fig3["reached_bound"] == (fig3["reach_states"] == 4032)
    fitness = read_csv(out / "figure3_fitness.csv")
    assert [int(r["generation"]) for r in fitness] == list(range(fig3["generations"] + 1))
    best = np.array([float(r["best_fitness"]) for r in fitness])
    assert np.all(np.diff(best) >= 0)  # elitism: the best never gets worse
    assert int(fitness[-1]["best_states"]) == fig3["reach_states"]
    gait = (out / "figure3_gait.txt").read_text()
    labels, rows, _ = parse_gait(gait.split("\nlimit cycle")[0])
    assert labels[:6] == ["L1", "L2", "L3", "R1", "R2", "R3"]
    assert "".join(row[0] for row in rows[:6]) == fig3["initial_condition"]


def test_figure5_is_the_papers_run_step_by_step(runs, results):
    fig5 = results["figure5"]
    assert (fig5["steps"], fig5["episodes"]) == (3000, 300)
    assert (fig5["optimal_return"], fig5["optimal_gain"], fig5["tripod_speed"]) == (60, 6, 6)
    assert 0 <= fig5["greedy_speed"] <= 6 and fig5["return_ratio"] <= 1
    steps = read_csv(runs[0] / "figure5_steps.csv")
    assert len(steps) == 3000
    t = np.array([int(r["step"]) for r in steps])
    episode = np.array([int(r["episode"]) for r in steps])
    np.testing.assert_array_equal(episode, (t - 1) // 10)
    assert {r["zones"] for r in steps[::10]} == {"BCBCBC"}  # every episode starts there
    p = np.array([float(r["p_explore"]) for r in steps])
    np.testing.assert_allclose(p, 1 - (t - 1) / 3000)  # the paper's linear p_explore
    odometer = np.array([float(r["odometer"]) for r in steps])
    reward = np.array([float(r["reward"]) for r in steps])
    fallen = np.array([r["fallen"] == "1" for r in steps])
    # the odometer runs over the whole run: it adds each step's distance (the reward, except
    # that a fall costs reward and walks nothing)
    np.testing.assert_allclose(np.diff(odometer, prepend=0.0), np.where(fallen, 0.0, reward))
    assert odometer[-1] == pytest.approx(fig5["final_odometer"])
    cubic = np.polynomial.Polynomial.fit(t, odometer, 3)
    np.testing.assert_allclose([float(r["odometer_cubic"]) for r in steps], cubic(t), atol=1e-6)
    slope = np.array([float(r["slope_cubic"]) for r in steps])
    np.testing.assert_allclose(slope, cubic.deriv()(t), atol=1e-9)
    assert fig5["final_slope"] == pytest.approx(slope[-1])


def test_figure6_windows(runs, results):
    windows = results["figure5"]["figure6"]
    assert [w["start"] for w in windows] == [0, 1000, 2000, 2900]
    for w in windows:
        assert w["episodes"] == 10 and 1 <= w["distinct_gaits"] <= 10
        assert 0 <= w["falls"] <= 100
    text = (runs[0] / "figure6_gaits.txt").read_text()
    diagrams = [block.split("\n", 1)[1] for block in text.strip().split("\n\n")]
    assert len(diagrams) == 4
    for diagram in diagrams:
        _, rows, caption = parse_gait(diagram)
        assert len(rows[0]) == 100 and caption.startswith("odometer ")
        legs = rows[:6]
        for column in range(0, 100, 10):
            assert "".join(row[column] for row in legs) == "BCBCBC"


def test_baselines_cover_every_per_step_learner(runs, results):
    out, table = runs[0], results["baselines"]
    budget = baselines_experiment.BUDGETS["smoke"]
    per_step = [name for name in LEARNERS if name != "ga" and name not in baselines.DEEP_BUILT_INS]
    assert list(table) == ["dp_optimum", "random_tables", *per_step]
    assert table["dp_optimum"]["return_ratio"]["mean"] == 1.0
    assert table["dp_optimum"]["speed"]["mean"] == 6.0
    for name in per_step:
        row = table[name]
        assert row["seeds"] == (budget.dqn_seeds if "dqn" in name else budget.seeds)
        assert row["steps"] == (budget.dqn_steps if "dqn" in name else budget.steps)
        for metric in ("return_ratio", "speed", "fall_rate"):
            summary = row[metric]
            assert summary["low"] <= summary["mean"] <= summary["high"]
        assert row["return_ratio"]["high"] <= 1 + 1e-9 and 0 <= row["speed"]["mean"] <= 6
    runs_csv = read_csv(out / "baselines_runs.csv")
    assert len(runs_csv) == sum(table[name]["seeds"] for name in per_step)
    assert {r["learner"] for r in runs_csv} == set(per_step)
    header = next(csv.reader((out / "baselines.csv").open()))
    assert header[:4] == ["learner", "seeds", "steps", "optimal_seeds"]
    assert "return_ratio_mean" in header and "speed_high" in header
    assert f"| cooperative_q | 2 | {budget.steps} |" in (out / "baselines.md").read_text()


def test_figure5_is_the_baselines_first_cooperative_q_run():
    full = baselines_experiment.BUDGETS["full"]
    first = next(s for s in baselines.specs(full, SEED, 20) if s.algo == LEARNER)
    spec = kafka_spec(LEARNER, LEARNER_OPTIONS, SEED, STEPS, full.long_run_steps)
    assert first == spec and first.seed == SEED


def test_past_the_bound_the_sensitivity_and_the_damage(runs, results):
    out, config = runs[0], results["config"]["budgets"]
    beyond, fig3 = results["figure3"]["beyond"], results["figure3"]
    assert beyond["history_states"][0] == fig3["reach_states"]  # it starts from phi_tripod
    assert np.all(np.diff(beyond["history_states"]) > 0)  # every sweep it keeps improves
    assert beyond["reach_states"] == beyond["history_states"][-1] <= 4096
    rows = read_csv(out / "sensitivity.csv")
    assert [r["varied"] for r in rows] == ["paper", *["gamma"] * 4, *["initial_value"] * 2,
                                           "p0", *["fall_penalty"] * 2]  # fmt: skip
    assert {float(r["gamma"]) for r in rows} == {0.0, 0.3, 0.5, 0.7, 0.9}
    assert {float(r["fall_penalty"]) for r in rows} == {0.0, 0.5, 1.0}
    for row in rows:
        assert int(row["seeds"]) == config["sensitivity"]["seeds"]
        low, mean, high = (float(row[f"return_ratio_{k}"]) for k in ("low", "mean", "high"))
        assert low <= mean <= high <= 1 + 1e-9
        assert 0 <= float(row["good_return_fraction"]) <= 1
    assert float(rows[-2]["optimal_gain"]) == 8.0  # no fall penalty: the falling gait's 8
    damage = results["damage"]
    assert list(damage) == ["no_damage", "p_fail_0.1", "front_leg_stuck", "centre_leg_stuck",
                            "rear_leg_stuck"]  # fmt: skip
    for variant, table in damage.items():
        best_return, gain = table["optimum"]
        if variant == "no_damage":
            assert (best_return, gain) == (60.0, 6.0)
        else:  # noise and damage cost speed, even at the optimum
            assert best_return < 60.0 and gain < 6.0
        assert set(table) >= {"dp_optimum", "cooperative_q", "hysteretic_q"}
        assert ("ga" in table) == (variant != "no_damage")
        for name, row in table.items():
            if name not in ("optimum", "dp_optimum"):
                assert row["return_ratio"]["high"] <= 1 + 1e-9


def test_physics_section(runs, results):
    out, config = runs[0], results["config"]["budgets"]["physics"]
    report, found = (out / "report.md").read_text(), results["physics"]
    assert set(physics.FILES.values()) <= set(results["files"])
    gif = (out / physics.FILES["gif"]).read_bytes()
    assert gif.startswith(b"GIF89a") and len(gif) < 500_000
    assert "](physics_tripod.gif)" in report
    assert found["deterministic"] and found["rollouts"] == 1  # the defaults draw nothing
    tripod, phi = found["tripods"]
    assert (tripod["model"]["speed"], tripod["model"]["return_ratio"]) == (6.0, 1.0)
    assert tripod["body"]["speed"] >= 4.0 and tripod["body"]["falls"] == 0
    assert phi["start"] == results["figure3"]["initial_condition"]
    on_body = (out / "physics_gaits.txt").read_text().split("\n\n")[1]  # the DP tripod's
    assert on_body.startswith(f"{physics.TRIPOD} on {physics.PLACES['body']} from BCBCBC")
    _, rows, _ = parse_gait(on_body.split("\n", 1)[1])  # the zones as the body measured them
    assert "".join(row[0] for row in rows[:6]) == "BCBCBC"
    assert len(rows[0]) == min(figure3_module.GAIT_STEPS, config["body_steps"]) + 1
    for a in found["agreement"].values():
        assert a["pairs"] == config["agreement_pairs"] and 0 <= a["chance"] <= 1
        assert a["fall_agreement"] == pytest.approx(1 - a["missed_falls"] - a["extra_falls"])
    seeds = {(line["learner"], line["learned_on"]): line["seeds"] for line in found["lines"]}
    assert seeds == {("random tables", "-"): config["transfer_seeds"]} | {
        (name, where): config["seeds" if where == "body" else "transfer_seeds"]
        for name in TABULAR_LEARNERS
        for where in ("model", "body")
    }
    # the tables walked on the body are the baselines' own: the same scores on the model
    kinematic = {(r["learner"], r["seed"]): r for r in read_csv(out / "baselines_runs.csv")}
    csv_rows = read_csv(out / "physics_runs.csv")
    walked = [r for r in csv_rows if r["learned_on"] == physics.PLACES["model"]]
    assert len(walked) == (len(TABULAR_LEARNERS) + 1) * config["transfer_seeds"]  # and random
    for row in walked[: -config["transfer_seeds"]]:  # the random tables last
        same = kinematic[row["learner"], row["seed"]]
        assert float(row["return_ratio_model"]) == pytest.approx(float(same["return_ratio"]))
    ranked = [(r["learned_on"], r["scored_on"]) for r in found["rankings"]]
    assert ranked == [("model", "model"), ("model", "body"), ("body", "body")]
    assert all(sorted(r["order"]) == sorted(TABULAR_LEARNERS) for r in found["rankings"])


def test_body_scores_are_the_physics_envs_episodes(controllers):
    env = kafka_physics_v0.parallel_env()
    chosen = [controllers[0], controllers[-1]]  # a learned and a random table
    for controller, score in zip(chosen, body.score(env.model, chosen, 10, 10), strict=True):
        episode = rollout(env, controller, seed=0)
        assert score["greedy_return"] == pytest.approx(episode["return"], abs=1e-9)
        assert score["speed"] == pytest.approx(episode["distance"] / 10, abs=1e-9)
        assert score["fall_rate"] == episode["falls"] / 10


def test_settled_is_the_step_from_which_a_walk_stays_on_the_cycle():
    cycle = np.array([1, 2])
    assert settled(np.array([5, 1, 5, 1, 2, 1]), cycle) == 3
    assert settled(np.array([1, 2]), cycle) == 0
    assert settled(np.array([1, 2, 5]), cycle) is None


def test_parse_gait_reads_back_what_gait_diagram_writes():
    history = np.array([[1, 2, 1, 2, 1, 2], [2, 0, 2, 0, 2, 0]])
    legs = ["L1", "L2", "L3", "R1", "R2", "R3"]
    text = gait_diagram(THREE_ZONES, legs, history, odometer=12.0, fallen=np.array([False, True]))
    labels, rows, caption = parse_gait(text)
    assert labels == ["L1", "L2", "L3", "R1", "R2", "R3", "fall"]
    assert rows == ["BC", "CA", "BC", "CA", "BC", "CA", ".X"]
    assert caption == "odometer 12.0 clicks"
    with pytest.raises(ValueError, match="equal rows"):
        parse_gait("L1 ABC\nL2 AB")


@pytest.mark.parametrize(
    "argv",
    [
        ["--n-seeds", "0"],
        ["--n-seeds", "many"],
        ["--seed", "-1"],
        ["--workers", "0"],
        ["--quick", "--smoke"],
        ["--colour", "red"],
    ],
)
def test_bad_flags_exit_2_with_a_message(argv, capsys):
    with pytest.raises(SystemExit) as done:
        main(["reproduce", *argv])
    assert done.value.code == 2
    assert "error:" in capsys.readouterr().err


def test_an_out_that_is_a_file_is_a_clear_error(tmp_path, capsys):
    (tmp_path / "taken").write_text("x")
    assert main(["reproduce", "--smoke", "--out", str(tmp_path / "taken")]) == 2
    err = capsys.readouterr().err
    assert "hexapod reproduce: error: --out" in err and "is not a directory" in err


def test_a_bad_option_in_a_real_process(tmp_path):
    result = subprocess.run(
        [sys.executable, "-m", "benchmarks.cli", "reproduce", "--n-seeds", "0"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert result.returncode == 2
    assert "--n-seeds: expected an integer >= 1, got '0'" in result.stderr
    assert "Traceback" not in result.stderr and not (tmp_path / "reproduction").exists()


# -- exact scores ---------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def controllers() -> list:
    learned = learn_seeds("hysteretic_q", "Kafka", range(3), steps=3000, share="roles")
    return [c.greedy_controller() for c in learned] + [random_controller(s) for s in range(3)]


def test_scores_without_noise_are_the_sweeps_rollouts(controllers):
    spec = kafka_spec("hysteretic_q", LEARNER_OPTIONS, 0, 3000, 300)
    model = kafka_v0.parallel_env().model
    for controller, exact in zip(
        controllers, scoring.score(model, controllers, 10, 300), strict=True
    ):
        sampled = runner.evaluate(spec, controller, runner.run_seeds(0)[1])
        for metric in sampled:
            assert exact[metric] == pytest.approx(sampled[metric], abs=1e-9), metric


def test_scores_under_action_failures_are_the_expectations_of_rollouts(controllers):
    env = kafka_v0.parallel_env(p_fail=0.2)
    (exact,) = scoring.score(env.model, controllers[:1], 10, 10)
    episodes = [rollout(env, controllers[0], seed) for seed in range(1500)]
    returns = np.array([e["return"] for e in episodes])
    assert exact["greedy_return"] == pytest.approx(returns.mean(), abs=4 * returns.std() / 40)
    falls = np.array([e["falls"] for e in episodes]) / 10
    assert exact["fall_rate"] == pytest.approx(falls.mean(), abs=4 * falls.std() / 40 + 1e-3)
    assert exact["optimal_return"] == pytest.approx(best_return(env.model, None, 10, 0.2))


# -- plots ----------------------------------------------------------------------------------------
def test_plots_say_what_they_show_in_words():
    spec = kafka_spec("hysteretic_q", LEARNER_OPTIONS, 4, 3000, 300, {"faults": {"L2": "stuck"}})
    assert plots.run_title(spec.to_dict()) == "hysteretic Q on Kafka, L2 stuck, seed 4"
    assert plots.variant_name("hexapod_envs/Cruse-v0", {"p_fail": 0.1}) == "Cruse, p_fail 0.1"


def test_learning_curves_and_scores_carry_the_optimum_and_share_their_scale():
    rows = []
    for algo, faults, level in (("hysteretic_q", {}, 10.0), ("cooperative_q", {}, -40.0),
                                ("hysteretic_q", {"L1": "stuck"}, 30.0)):  # fmt: skip
        for seed in range(2):
            spec = kafka_spec(algo, LEARNER_OPTIONS, seed, 3000, 300, {"faults": faults})
            best = 60.0 if not faults else 45.0
            metrics = {"return_ratio": level / best, "speed": 3.0, "optimal_return": best,
                       "optimal_gain": 6.0 if not faults else 4.5}  # fmt: skip
            curve = {"x_label": "episode", "y_label": "return", "x": [1, 2], "y": [level, level]}
            rows.append(make_row(spec.key, spec.to_dict(), metrics, curve, {}))
    runs = runs_of(rows)
    axes = [ax for ax in plots.learning_curves(runs, 0).axes if ax.get_visible()]
    assert len(axes) == 2 and len({ax.get_ylim() for ax in axes}) == 1  # one y scale
    optima = sorted(line.get_ydata()[0] for ax in axes for line in ax.lines if "DP" in
                    line.get_label())  # fmt: skip
    assert optima == [45.0, 60.0]
    assert {ax.get_title() for ax in axes} == {"Kafka, no faults", "Kafka, L1 stuck"}
    figure = plots.final_speeds(runs, ("return_ratio", "speed"))
    speed_axes = figure.axes[2:]
    assert len({ax.get_ylim() for ax in speed_axes}) == 1
    assert sorted(line.get_ydata()[0] for ax in speed_axes for line in ax.lines
                  if "DP" in line.get_label()) == [4.5, 6.0]  # fmt: skip


def test_generation_ticks_are_integers():
    curve = {"x_label": "generation", "y_label": "best fitness (x)", "x": [0, 1, 2], "y": [0, 1, 1]}
    (ax,) = plots.training_curve(curve, "a genetic algorithm").axes
    ax.figure.canvas.draw()
    assert all(float(t).is_integer() for t in ax.get_xticks())


# -- the harness's promises ------------------------------------------------------------------------
def sweep_runs(command: str):
    """The runs ``hexapod sweep ...`` (a command line) makes."""
    import shlex

    from benchmarks.cli import build_parser
    from benchmarks.commands.sweep import flags_of
    from benchmarks.sweep.grid import expand, sweep_from

    words = shlex.split(command)
    assert words[:2] == ["hexapod", "sweep"]
    return expand(sweep_from(None, flags_of(build_parser().parse_args(words[1:]))))


def test_the_sweep_commands_printed_are_the_reproductions_runs_seed_for_seed():
    from benchmarks.reproduce import damage
    from benchmarks.reproduce.experiments import damage as damage_experiment

    smoke = baselines_experiment.BUDGETS["smoke"]
    for specs in (
        baselines.specs(smoke, 4, 3),
        damage.specs(damage_experiment.BUDGETS["smoke"], 4),
    ):
        commands = baselines.sweep_commands(specs)
        assert {spec.key for c in commands for spec in sweep_runs(c)} == {s.key for s in specs}
    coop = next(s for s in baselines.specs(smoke, 0, 1) if s.algo == LEARNER)
    (swept,) = [s for s in sweep_runs(baselines.sweep_commands([coop])[0])]
    assert swept == coop  # the run a sweep makes of seed 0 is the reproduction's seed 0
    exact = runner.run_task([coop])[0]["metrics"]
    from benchmarks.reproduce.training import train_and_score

    assert train_and_score([coop.to_dict()])[0]["metrics"]["greedy_return"] == pytest.approx(
        exact["greedy_return"]
    )


def test_the_baselines_run_the_packages_learners_and_the_ones_named(monkeypatch):
    from agents.registry import BUILT_IN

    smoke = baselines_experiment.BUDGETS["smoke"]
    saved = LEARNERS.snapshot()
    try:
        LEARNERS["fmq_like"] = LEARNERS["hysteretic_q"]  # as an installed plug-in would be
        assert "fmq_like" not in baselines.learners()
        assert set(baselines.learners()) <= set(BUILT_IN)
        assert baselines.learners(["fmq_like"])[-1] == "fmq_like"
        assert {s.algo for s in baselines.specs(smoke, 0, 1, extra=["fmq_like"])} >= {"fmq_like"}
        entry = "agents.q_learning:HystereticQ"  # a learner named by its class, not registered
        assert entry in {s.algo for s in baselines.specs(smoke, 0, 1, extra=[entry])}
        assert baselines.is_dqn("agents.dqn:SharedDQN") and not baselines.is_dqn(entry)
        for bad, message in (("nope", "not in the registry"), ("ga", "no budget of steps"),
                             ("cooperative_q", "named twice")):  # fmt: skip
            with pytest.raises(ValueError, match=message):
                baselines.learners([bad])
    finally:
        LEARNERS.restore(saved)


def test_the_baselines_and_damage_sections_print_their_sweep_commands(runs):
    from benchmarks.reproduce.experiments import damage as damage_experiment

    out = runs[0]
    sections = {
        part.partition("\n")[0]: part for part in (out / "report.md").read_text().split("\n## ")
    }
    for module, table in ((baselines_experiment, "baselines.md"), (damage_experiment, "damage.md")):
        for text in (sections[module.TITLE], (out / table).read_text()):
            commands = text.partition("```\n")[2].partition("```")[0].splitlines()
            assert commands and all(c.startswith("hexapod sweep --algo ") for c in commands)
    assert "--algo cooperative_q" in sections[baselines_experiment.TITLE]


def test_learners_reach_the_baselines_experiment_with_opt_in_experiments(tmp_path, monkeypatch):
    from benchmarks.reproduce import pipeline

    saved, given = LEARNERS.snapshot(), {}

    def interrupted(experiments, out, effort, seed, seeds, workers, learners=(), only=None):
        given.update(ids=[m.ID for m in experiments], learners=list(learners))
        raise KeyboardInterrupt

    monkeypatch.setattr(pipeline, "reproduce", interrupted)
    try:
        LEARNERS["fmq_like"] = LEARNERS["hysteretic_q"]
        argv = ["reproduce", "--smoke", "--out", str(tmp_path / "out"), "--algo", "fmq_like"]
        assert main([*argv, "--with", "search"]) == 130
        assert given["learners"] == ["fmq_like"] and "search" in given["ids"]
        contexts = pipeline.contexts(EXPERIMENTS, tmp_path, "smoke", 0, 1, given["learners"])
        context = contexts[EXPERIMENTS.index(baselines_experiment)]
        algos = {s["algo"] for job in baselines_experiment.jobs(context) for s in job.args[0]}
        assert "fmq_like" in algos and "cooperative_q" in algos
        plain = pipeline.contexts(EXPERIMENTS, tmp_path, "smoke", 0, 1)
        context = plain[EXPERIMENTS.index(baselines_experiment)]
        assert "fmq_like" not in {
            s["algo"] for job in baselines_experiment.jobs(context) for s in job.args[0]
        }
    finally:
        LEARNERS.restore(saved)


def test_bad_learners_exit_2_before_any_work(tmp_path, capsys):
    out = tmp_path / "never"
    assert main(["reproduce", "--smoke", "--out", str(out), "--algo", "nope"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "learner 'nope': not in the registry" in err
    assert not out.exists()


def test_a_full_disk_is_one_line_leaves_no_temporary_file_and_marks_the_folder(
    tmp_path, monkeypatch, capsys
):
    import errno
    import io

    from hexapod_envs import files

    class FullDisk(io.BytesIO):
        def write(self, data):
            raise OSError(errno.ENOSPC, "No space left on device")

    real, opened = files.os.fdopen, []

    def fdopen(fd, mode):  # the disk fills after the first file (the INCOMPLETE marker)
        opened.append(fd)
        if len(opened) == 1:
            return real(fd, mode)
        real(fd, mode).close()
        return FullDisk()

    monkeypatch.setattr(files.os, "fdopen", fdopen)
    out = tmp_path / "out"
    assert main(["reproduce", "--smoke", "--workers", "1", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    last = err.splitlines()[-1]  # after the progress bar
    assert last.startswith("hexapod reproduce: error: [Errno 28] ") and "Traceback" not in err
    assert "cannot write it: No space left on device" in last and str(out) in last
    assert [p.name for p in out.iterdir()] == ["INCOMPLETE"]  # no .tmp, marked incomplete


def test_an_interrupted_rerun_leaves_its_folder_marked_incomplete(tmp_path, monkeypatch):
    from benchmarks.reproduce import pipeline

    out = tmp_path / "out"
    out.mkdir()
    (out / "report.md").write_text("a finished run's report")

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(pipeline, "reproduce", interrupted)
    assert main(["reproduce", "--smoke", "--out", str(out)]) == 130
    assert "interrupted or failed" in (out / "INCOMPLETE").read_text()


def test_a_degenerate_correlation_is_none_and_json_is_finite(tmp_path):
    from benchmarks.files import write_json
    from hexapod_envs.physics.agreement import pearson

    assert pearson(np.ones(5), np.arange(5.0)) is None
    assert pearson(np.arange(1.0), np.arange(1.0)) is None
    assert pearson(np.arange(5.0), np.arange(5.0)) == pytest.approx(1.0)
    with pytest.raises(ValueError, match=r"r\.json: the value\['a'\]\[1\] \(nan\) is not a finite"):
        write_json(tmp_path / "r.json", {"a": [1.0, float("nan")]})
    assert not list(tmp_path.iterdir())
