"""The mutation command's bookkeeping (``benchmarks/mutation.py``), without running mutmut: the
modules and tests it reads from ``pyproject.toml``, the accepted equivalents it reads from
``docs/mutation-equivalents.md``, how it scores a module's results, its table and its refusals."""

import json
from pathlib import Path

import pytest

from benchmarks import mutation

CORES = [
    "hexapod_envs/model.py",
    "hexapod_envs/simulator.py",
    "hexapod_envs/basis.py",
    "hexapod_envs/stability.py",
    "hexapod_envs/zones.py",
    "hexapod_envs/analysis/optimal.py",
    "hexapod_envs/physics/layout.py",
    "hexapod_envs/physics/postures.py",
    "hexapod_envs/physics/robots.py",
    "agents/q_learning.py",
    "agents/base.py",
    "agents/training.py",
]


def test_every_core_module_is_run_with_existing_test_files_its_own_included():
    table = mutation.modules()
    assert sorted(table) == sorted(CORES)
    for path, tests in table.items():
        own = f"tests/{Path(path).parts[0]}/test_mutation_{Path(path).stem}.py"
        assert own in tests, path
        for test in tests:
            assert (mutation.ROOT / test.split("::")[0]).is_file(), test


def test_each_accepted_equivalent_names_a_mutant_of_a_core_module_once():
    names = mutation.accepted_equivalents()
    text = mutation.EQUIVALENTS.read_text()
    assert len(names) == text.count("\n- `") > 100
    modules = {mutation.dotted(path) for path in CORES}
    for name in names:
        module, _, function = name.rpartition(".")
        assert module in modules and "__mutmut_" in function, name


def write_results(scratch: Path, path: str, codes: dict) -> None:
    meta = scratch / Path(path).stem / "mutants" / f"{path}.meta"
    meta.parent.mkdir(parents=True)
    meta.write_text(json.dumps({"exit_code_by_key": codes}))


def test_a_module_is_scored_killed_over_all_but_the_accepted_equivalents(tmp_path, monkeypatch):
    monkeypatch.setattr(mutation, "SCRATCH", tmp_path)
    codes = {"m.f__mutmut_1": 1, "m.f__mutmut_2": -24, "m.f__mutmut_3": 0, "m.f__mutmut_4": 0}
    codes |= {"m.f__mutmut_5": 33, "m.f__mutmut_6": None}
    write_results(tmp_path, "agents/q_learning.py", codes)
    score = mutation.score("agents/q_learning.py", {"m.f__mutmut_4", "m.f__mutmut_2"})
    assert (score.killed, score.equivalent) == (2, 1)  # a time-out (-24) counts killed
    assert score.killed_equivalents == ["m.f__mutmut_2"]  # killed: its entry is stale
    assert score.survivors == ["m.f__mutmut_3"]
    assert score.untested == ["m.f__mutmut_5", "m.f__mutmut_6"]
    assert score.judged == 5 and score.percent == pytest.approx(40.0)
    nothing = mutation.score("agents/base.py", set())  # never run
    assert nothing.judged == 0 and nothing.percent == 100.0


def test_the_report_prints_each_module_the_total_and_what_is_left(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(mutation, "SCRATCH", tmp_path)
    write_results(tmp_path, "hexapod_envs/zones.py", {"z.f__mutmut_1": 1, "z.f__mutmut_2": 0})
    write_results(tmp_path, "agents/base.py", {"b.f__mutmut_1": 1})
    monkeypatch.setattr(mutation, "accepted_equivalents", lambda: {"b.f__mutmut_1"})
    argv = ["--report-only", "--module", "zones", "--module", "base"]
    assert mutation.main(argv) == 1  # zones at 50 %, under the floor
    out = capsys.readouterr().out
    assert "hexapod_envs.zones" in out and " 50.0%" in out and "100.0%" in out
    assert "\nall " in out and "left: z.f__mutmut_2" in out
    assert "listed as equivalent" in out and out.rstrip().endswith("b.f__mutmut_1")
    assert mutation.main([*argv, "--floor", "50"]) == 0


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--module", "nosuch"], "--module 'nosuch' is not one of"),
        (["--workers", "0"], "--workers must be at least 1, got 0"),
        (["--report-only", "--survivors"], "not allowed with argument"),
    ],
)
def test_bad_options_exit_2_naming_them(argv, message, capsys):
    with pytest.raises(SystemExit) as exited:
        mutation.main(argv)
    assert exited.value.code == 2 and message in capsys.readouterr().err
