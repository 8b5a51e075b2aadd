"""The README's Python examples run as written (they are what a new user copies first), and a
``print(...)  # -> text`` line prints that text."""

import contextlib
import io
import re
from pathlib import Path

README = Path(__file__).resolve().parents[1] / "README.md"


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
