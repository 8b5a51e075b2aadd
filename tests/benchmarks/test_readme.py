"""The README's Python examples run as written (they are what a new user copies first), and a
``print(...)  # -> text`` line prints that text; its figures of a reproduction are
docs/results.json's (``hexapod readme``), and ``--check`` catches a drift."""

import contextlib
import io
import json
import re
from pathlib import Path

README = Path(__file__).resolve().parents[2] / "README.md"
RESULTS = README.parent / "docs" / "results.json"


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

    assert main(["readme", "--results", str(RESULTS), "--readme", str(README), "--check"]) == 0


def test_readme_check_shows_a_drifted_number_and_writing_mends_it(tmp_path, capsys):
    from benchmarks.cli import main

    results = json.loads(RESULTS.read_text())
    results["figure5"]["final_slope"] = 5.04  # a drift in the code's numbers
    drifted = tmp_path / "results.json"
    drifted.write_text(json.dumps(results))
    readme = tmp_path / "README.md"
    readme.write_text(README.read_text())
    argv = ["readme", "--results", str(drifted), "--readme", str(readme)]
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
    assert "--results: expected a hexapod-gaits/reproduction file" in capsys.readouterr().err
    bare = tmp_path / "README.md"
    bare.write_text("# nothing generated here\n")
    assert main(["readme", "--results", str(RESULTS), "--readme", str(bare)]) == 2
    assert "README: generated blocks []" in capsys.readouterr().err
