"""The README's Python examples run as written (they are what a new user copies first)."""

import re
from pathlib import Path

README = Path(__file__).resolve().parents[1] / "README.md"


def test_readme_examples_run(tmp_path, monkeypatch):
    blocks = re.findall(r"```python\n(.*?)```", README.read_text(), re.S)
    assert len(blocks) >= 4
    monkeypatch.chdir(tmp_path)  # the examples write files
    for block in blocks:
        exec(compile(block, str(README), "exec"), {})
    assert (tmp_path / "controller.json").exists()
