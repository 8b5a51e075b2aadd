"""A new experiment is one module and one entry in ``EXPERIMENTS``: a tiny opt-in experiment,
built here as a module object, runs in a serial smoke reproduction beside the others (its job, its
file, its results key, its section and its claim appear), and every other file is the session's
pooled reproduction's, byte for byte (the same seed gives the same files, whatever the workers).
``--with`` refuses unknown ids and missing needs."""

from __future__ import annotations

import json
import sys
import types
from dataclasses import dataclass

import numpy as np
import pytest
from smoke import SMOKE_SEED

from benchmarks.cli import main
from benchmarks.files import write_text
from benchmarks.reproduce import experiments
from benchmarks.reproduce.experiment import Claim, Section
from benchmarks.reproduce.jobs import Job

TINY = "tiny_experiment_under_test"
"""The module name of the tiny experiment (its jobs import it by name)."""


@dataclass(frozen=True)
class TinyBudget:
    """Draws per job."""

    draws: int


def tiny_module() -> types.ModuleType:
    """An experiment module built in the test: two jobs drawing numbers from the seed, a file of
    their sum, a claim; it needs Figure 3 and reads its reach."""
    module = types.ModuleType(TINY)

    def draw(seed: int, n: int) -> float:
        return float(np.random.default_rng(seed).random(n).sum())

    def jobs(context) -> list[Job]:
        n = context.budget.draws
        return [Job(f"draw {i}", f"{TINY}:draw", (context.seed + i, n), 0.01) for i in range(2)]

    def finish(results, context, finished) -> Section:
        total = sum(results)
        write_text(context.out / "tiny.txt", f"{total!r}\n")
        reach = finished["figure3"].results["reach_states"]
        return Section(
            "tiny",
            "A tiny experiment",
            f"The draws add up to {total:.3f}; φ_tripod reached {reach} joint states.\n",
            {"total": total, "reach_states": reach},
            ["tiny.txt"],
            [Claim("the tiny draws", "-", f"{total:.3f}")],
        )

    module.__dict__.update(
        ID="tiny",
        TITLE="A tiny experiment",
        Budget=TinyBudget,
        BUDGETS={e: TinyBudget(d) for e, d in (("full", 100), ("quick", 10), ("smoke", 3))},
        NEEDS=("figure3",),
        OPT_IN=True,
        jobs=jobs,
        finish=finish,
        draw=draw,
    )
    return module


@pytest.fixture
def with_tiny(monkeypatch) -> types.ModuleType:
    module = tiny_module()
    monkeypatch.setitem(sys.modules, TINY, module)
    monkeypatch.setattr(experiments, "EXPERIMENTS", [*experiments.EXPERIMENTS, module])
    return module


def test_a_new_experiment_is_one_module_and_one_entry(with_tiny, smoke_reproduction, tmp_path):
    pooled = smoke_reproduction[0]
    out = tmp_path / "serial"
    argv = ["reproduce", "--smoke", "--out", str(out), "--seed", str(SMOKE_SEED)]
    assert main([*argv, "--workers", "1", "--with", "tiny"]) == 0
    data = json.loads((out / "results.json").read_text())
    expected = sum(float(np.random.default_rng(SMOKE_SEED + i).random(3).sum()) for i in range(2))
    assert data["tiny"]["total"] == pytest.approx(expected)
    assert data["tiny"]["reach_states"] == data["figure3"]["reach_states"]
    assert list(data)[-2:] == ["tiny", "files"]  # after the experiments before it
    assert data["config"]["with"] == ["tiny"] and data["config"]["budgets"]["tiny"] == {"draws": 3}
    assert "tiny.txt" in data["files"] and (out / "tiny.txt").read_text() == f"{expected!r}\n"
    report = (out / "report.md").read_text()
    assert report.index("## A tiny experiment\n") < report.index("## Files\n")
    assert f"| the tiny draws | - | {expected:.3f} |" in report
    assert "--with tiny`" in report
    # everything else is the pooled run's, byte for byte
    theirs = {p.name for p in pooled.iterdir()}
    assert {p.name for p in out.iterdir()} == theirs | {"tiny.txt"}
    for name in theirs - {"report.md", "results.json"}:
        assert (out / name).read_bytes() == (pooled / name).read_bytes(), name
    pooled_data = json.loads((pooled / "results.json").read_text())
    for key in pooled_data.keys() - {"config", "files"}:
        assert data[key] == pooled_data[key], key


def test_an_opt_in_experiment_runs_only_when_asked_for(with_tiny):
    assert with_tiny not in experiments.select()
    assert experiments.select(["tiny"])[-1] is with_tiny


def test_with_an_unknown_id_exits_2_listing_the_known_ones(tmp_path, capsys):
    assert main(["reproduce", "--smoke", "--out", str(tmp_path / "x"), "--with", "nope"]) == 2
    err = capsys.readouterr().err
    ids = ", ".join(module.ID for module in experiments.EXPERIMENTS)
    assert "hexapod reproduce: error: --with: unknown experiment 'nope'" in err and ids in err
    assert not (tmp_path / "x").exists()


def test_an_experiment_needing_one_that_does_not_run_is_refused(with_tiny):
    with pytest.raises(ValueError, match="'tiny' needs 'figure3', which does not run"):
        experiments.select(["tiny"], [with_tiny])


def test_every_experiment_keeps_the_contract():
    ids = [module.ID for module in experiments.EXPERIMENTS]
    assert len(set(ids)) == len(ids)
    for module in experiments.EXPERIMENTS:
        assert set(module.BUDGETS) == {"full", "quick", "smoke"}, module.ID
        assert all(isinstance(b, module.Budget) for b in module.BUDGETS.values()), module.ID
        assert set(module.NEEDS) <= set(ids) - {module.ID}, module.ID
        assert module.__doc__ and callable(module.jobs) and callable(module.finish)


def test_a_section_is_its_heading_then_its_body():
    section = Section("x", "Title", "body\n", {})
    assert section.text == "## Title\n\nbody\n"


def test_only_runs_the_experiments_named_and_what_they_need(with_tiny, tmp_path, capsys):
    assert [m.ID for m in experiments.select(only=["tiny"])] == ["figure3", "tiny"]
    assert [m.ID for m in experiments.select(only=["figure5", "baselines"])] == [
        "figure5",
        "baselines",
    ]
    out = tmp_path / "only"
    argv = ["reproduce", "--smoke", "--out", str(out), "--seed", str(SMOKE_SEED), "--workers", "1"]
    assert main([*argv, "--only", "tiny"]) == 0
    data = json.loads((out / "results.json").read_text())
    assert [key for key in data if key not in ("format", "version", "config", "files")] == [
        "figure3",
        "tiny",
    ]
    assert data["config"]["only"] == ["tiny"] and list(data["config"]["budgets"]) == [
        "figure3",
        "tiny",
    ]
    assert "Figure 3: phi_tripod" in capsys.readouterr().out  # the headlines of what ran
    report = (out / "report.md").read_text()
    assert f"--seed {SMOKE_SEED} --only tiny`" in report and "## Figure 5" not in report


def test_only_refuses_an_unknown_id_and_with_beside_it(tmp_path, capsys):
    out = str(tmp_path / "x")
    assert main(["reproduce", "--smoke", "--out", out, "--only", "nope"]) == 2
    assert "--only: unknown experiment 'nope'" in capsys.readouterr().err
    with pytest.raises(SystemExit) as done:
        main(["reproduce", "--out", out, "--only", "figure5", "--with", "continuous"])
    assert done.value.code == 2 and "not allowed with argument" in capsys.readouterr().err
    assert not (tmp_path / "x").exists()
