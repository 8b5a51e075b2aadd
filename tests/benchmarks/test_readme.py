"""The README's Python examples run as written (they are what a new user copies first), and a
``print(...)  # -> text`` line prints that text; its figures of a reproduction are
docs/results.json's (``hexapod readme``), and ``--check`` catches a drift."""

import contextlib
import io
import json
import re
from pathlib import Path

import pytest

README = Path(__file__).resolve().parents[2] / "README.md"
RESULTS = README.parent / "docs" / "results.json"
OPT_IN = sorted(README.parent.glob("docs/results-*.json"))
"""The opt-in experiments' results, one ``hexapod reproduce --only ID`` run each."""
RESULT_FILES = [str(path) for path in (RESULTS, *OPT_IN)]


def test_readme_examples_run(tmp_path, monkeypatch):
    blocks = re.findall(r"```python\n(.*?)```", README.read_text(), re.S)
    assert len(blocks) >= 4
    monkeypatch.chdir(tmp_path)  # the examples write files
    printed = 0
    for block in blocks:
        out = io.StringIO()
        with contextlib.redirect_stdout(out):
            exec(compile(block, str(README), "exec"), {})
        for expected in re.findall(r"^print\(.*\)  # -> (.+)$", block, re.M):
            assert expected in out.getvalue(), (expected, out.getvalue())
            printed += 1
    assert printed >= 2
    assert (tmp_path / "controller.json").exists()


def test_the_readme_figures_are_docs_results(capsys):
    from benchmarks.cli import main

    assert main(["readme", "--results", *RESULT_FILES, "--readme", str(README), "--check"]) == 0


def test_readme_check_shows_a_drifted_number_and_writing_mends_it(tmp_path, capsys):
    from benchmarks.cli import main

    results = json.loads(RESULTS.read_text())
    results["figure5"]["final_slope"] = 5.04  # a drift in the code's numbers
    drifted = tmp_path / "results.json"
    drifted.write_text(json.dumps(results))
    readme = tmp_path / "README.md"
    readme.write_text(README.read_text())
    argv = ["readme", "--results", str(drifted), *RESULT_FILES[1:], "--readme", str(readme)]
    assert main([*argv, "--check"]) == 1
    out = capsys.readouterr()
    assert (
        "+| cooperative Q-learning after 3000 steps | close to the tripod | 5.0 clicks/step"
        in out.out
    )
    assert "disagrees with" in out.err
    assert main(argv) == 0 and main([*argv, "--check"]) == 0
    assert readme.read_text().count("5.0 clicks/step (odometer slope)") == 1


def test_readme_refuses_results_of_another_format_and_missing_markers(tmp_path, capsys):
    from benchmarks.cli import main

    other = tmp_path / "other.json"
    other.write_text(json.dumps({"format": "something else"}))
    assert main(["readme", "--results", str(other), "--readme", str(README), "--check"]) == 2
    assert f"--results {other}: expected a hexapod-gaits/reproduction file" in (
        capsys.readouterr().err
    )
    bare = tmp_path / "README.md"
    bare.write_text("# nothing generated here\n")
    assert main(["readme", "--results", *RESULT_FILES, "--readme", str(bare)]) == 2
    assert "README: generated blocks []" in capsys.readouterr().err


def _block(text, name):
    return re.search(
        rf"<!-- reproduction: {name} -->\n(.*?)<!-- /reproduction: {name} -->", text, re.S
    )[1]


def test_docs_results_is_a_default_full_run_as_ci_reproduces_it():
    from benchmarks.commands.readme import default_results
    from benchmarks.reproduce.experiments import EXPERIMENTS, select
    from benchmarks.reproduce.readme import READS

    config = json.loads(RESULTS.read_text())["config"]
    assert (config["effort"], config["seed"], config["seeds"], config["with"], config["only"]) == (
        "full",
        0,
        None,
        [],
        None,
    )
    default = [m.ID for m in select()]
    assert list(config["budgets"]) == default
    opt_in = {m.ID for m in EXPERIMENTS} - set(default)
    assert opt_in  # an opt-in experiment exists, left out
    assert set(READS) <= set(default)
    # each opt-in experiment has its own full run of seed 0, the readme's default
    assert [str(README.parent / name) for name in default_results()] == RESULT_FILES
    for path in OPT_IN:
        name = path.stem.removeprefix("results-")
        config = json.loads(path.read_text())["config"]
        assert (config["effort"], config["seed"], config["seeds"], config["only"]) == (
            "full",
            0,
            None,
            [name],
        )
        assert list(config["budgets"]) == [name] and name in opt_in


def test_results_of_two_runs_combine_by_id_and_refuse_a_clash():
    from benchmarks.reproduce.readme import combine

    default = json.loads(RESULTS.read_text())
    extra = {**default, "config": {**default["config"], "budgets": {"tiny": {}}}, "tiny": {"x": 1}}
    for key in list(extra):
        if key not in ("format", "version", "config", "files", "tiny"):
            del extra[key]
    combined = combine({"a.json": default, "b.json": extra})
    assert combined["tiny"] == {"x": 1} and combined["config"]["budgets"]["tiny"] == {}
    assert combined["figure3"] == default["figure3"] and "tiny" not in default
    with pytest.raises(ValueError, match=r"--results b\.json: 'figure3' is in an earlier file"):
        combine({"a.json": default, "b.json": {**extra, "figure3": {}}})
    other_seed = {**extra, "config": {**extra["config"], "seed": 1}}
    with pytest.raises(ValueError, match=r"--results b\.json: seed 1, but a\.json has 0"):
        combine({"a.json": default, "b.json": other_seed})
    with pytest.raises(ValueError, match=r"--results b\.json: no figure3"):
        combine({"b.json": extra})


def test_the_new_experiments_blocks_quote_their_seeds_and_settings():
    from agents.registry import TABULAR_LEARNERS
    from benchmarks.reproduce.readme import best_share
    from benchmarks.sweep.plots import learner_name

    text, results = README.read_text(), json.loads(RESULTS.read_text())
    names = (
        "model",
        "body",
        "body_findings",
        "seeds_findings",
        "search_findings",
        "noise_findings",
    )
    flat = {name: " ".join(_block(text, name).split()) for name in names}
    others = [learner_name(name) for name in TABULAR_LEARNERS if name != "cooperative_q"]
    assert f"| {' / '.join(others)}, same experiment |" in flat["model"]
    assert all(learner_name(name) in flat["body"] for name in TABULAR_LEARNERS)
    best = best_share(results["seeds_at_optimum"])
    assert f"{best['label']}: {best['at_optimum']}/{best['seeds']}" in flat["model"]
    assert f"for {best['seeds']} seeds per learner and setting" in flat["seeds_findings"]
    assert f"{best['label']} {best['at_optimum']}/{best['seeds']}" in flat["seeds_findings"]
    search = results["search"]
    assert f"{search['trials']} trials of {search['seeds']} seeds" in flat["search_findings"]
    fresh = search["best_held_out"]
    assert (
        f"on {fresh['seeds']} fresh seeds it walks {fresh['speed_mean']:.2f}"
        in flat["search_findings"]
    )
    proposed = results["noise"]["protocols"][-1]
    assert f"random starts for {proposed['steps']} steps" in flat["noise_findings"]
    assert f"{proposed['seeds_at_target']}/{proposed['seeds']} seeds at" in flat["noise_findings"]
    seeds = results["body_seeds"]["rows"][0]["seeds"]
    assert f"({seeds} seeds per tabular learner)" in flat["body"]
    assert f"({seeds} seeds per tabular learner, the baselines' first)" in flat["body_findings"]
    assert f"all {len(TABULAR_LEARNERS)} tabular learners" in flat["body_findings"]


@pytest.mark.parametrize(
    ("experiment", "path", "value", "shown"),
    [
        ("search", ("best_held_out", "speed_mean"), 4.4437, "4.44"),
        ("noise", ("protocols", -1, "ratio_mean"), 0.4321, "0.43"),
        ("seeds_at_optimum", ("rows", 0, "at_optimum"), 173, "173/"),
        ("body_seeds", ("rows", 0, "at_optimum"), 17, "17/"),
    ],
)
def test_readme_check_catches_a_drift_in_a_new_experiments_number(
    tmp_path, capsys, experiment, path, value, shown
):
    from benchmarks.cli import main

    results = json.loads(RESULTS.read_text())
    *parents, key = path
    node = results[experiment]
    for step in parents:
        node = node[step]
    assert node[key] != value
    node[key] = value
    drifted, readme = tmp_path / "results.json", tmp_path / "README.md"
    drifted.write_text(json.dumps(results))
    readme.write_text(README.read_text())
    argv = ["readme", "--results", str(drifted), *RESULT_FILES[1:], "--readme", str(readme)]
    assert main([*argv, "--check"]) == 1
    added = [line for line in capsys.readouterr().out.splitlines() if line.startswith("+")]
    assert any(shown in line for line in added[1:]), added
    assert main(argv) == 0 and main([*argv, "--check"]) == 0
