"""The ``hexapod`` command end to end: the console script, the help and the command registry,
and every kind of bad input."""

from __future__ import annotations

from importlib.metadata import entry_points

import pytest
from cli_helpers import hexapod

from benchmarks.cli import build_parser, main
from benchmarks.commands import COMMANDS


# -- help and the command registry ----------------------------------------------------------------
def test_the_console_script_is_the_cli():
    (script,) = entry_points(group="console_scripts", name="hexapod")
    assert script.value == "benchmarks.cli:main"


def test_help_lists_every_command_and_explains_every_option(tmp_path, capsys):
    result = hexapod("--help", cwd=tmp_path)
    assert result.returncode == 0
    for name in COMMANDS:
        assert name in result.stdout
    commands = build_parser()._subparsers._group_actions[0].choices
    assert set(commands) == set(COMMANDS)
    for name, parser in commands.items():
        with pytest.raises(SystemExit) as done:
            main([name, "--help"])
        assert done.value.code == 0
        text = capsys.readouterr().out
        for action in parser._actions:
            assert not action.option_strings or action.help, (name, action.dest)
            for flag in action.option_strings:
                assert flag in text, (name, flag)
        if name in ("train", "sweep"):  # every learner and the budget it takes
            assert "cooperative_q   --episodes or --steps" in text
            assert "ga              --generations" in text and "share roles" in text
            assert ("exactly one is required" in text) == (name == "train")
        if name == "sweep":
            assert "runs its code" in text


# -- bad input ------------------------------------------------------------------------------------
BAD_TOML = {
    "bad.toml": "algos = [ga\n",
    "unknown.toml": 'colour = "red"\n',
    "type.toml": 'n_seeds = "two"\nepisodes = 5\n',
    "typo.toml": "episodes = 5\n[learner_options.cooperative_q]\ngama = 0.9\n",
}


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["sweep", "--algo", "nope", "--episodes", "5"], "learner 'nope': not in the registry"),
        (["sweep", "--vary", "p_fail", "2", "--episodes", "5"], "p_fail"),
        (["sweep", "--vary", "colour", "red", "--episodes", "5"], "unknown option"),
        (["sweep", "--vary", "p_fail", "--episodes", "5"], "--vary p_fail: give at least one"),
        (["sweep", "--vary", "zones", "3", "--vary", "zones", "4", "--episodes", "5"], "twice"),
        (["sweep", "--env", "Nope", "--episodes", "5"], "not a preset"),
        (["sweep"], "budget"),
        (["sweep", "--steps", "5", "--episodes", "5"], "budget: learner 'cooperative_q'"),
        (["sweep", "--episodes", "5", "--address", "auto"], "address: only the 'ray'"),
        (
            ["sweep", "--episodes", "5", "--executor", "ray", "--address", "127.0.0.1:1"],
            "address: no Ray cluster answers at '127.0.0.1:1'",
        ),
        (["sweep", "--episodes", "5", "--learner-option", "gamma", "2"], "gamma"),
        (["sweep", "--episodes", "5", "--learner-option", "cooperative_q.nope", "1"], "nope"),
        (["sweep", "--episodes", "5", "--learner-option", "ga.elitism", "1"], "not in algos"),
        (["sweep", "--config", "missing.toml"], "missing.toml: no such file"),
        (["sweep", "--config", "bad.toml"], "bad.toml: not valid TOML"),
        (["sweep", "--config", "unknown.toml"], "unknown key(s) ['colour']"),
        (["sweep", "--config", "type.toml"], "n_seeds: expected an integer >= 1, got 'two'"),
        (
            ["sweep", "--config", "typo.toml"],
            "learner 'cooperative_q': no option 'gama' (did you mean 'gamma'?); its options are "
            "['exploration', 'gamma', 'initial_value', 'share']",
        ),
        (["sweep", "--episodes", "5", "--learner-option", "seed", "1"], "the run's seed"),
        (
            [
                "sweep",
                "--episodes",
                "5",
                "--zipped",
                "n_pairs",
                "2",
                "3",
                "--zipped",
                "init",
                "BCBC",
            ],
            "zipped[0]: the value lists differ in length",
        ),
        (["report", "missing.jsonl"], "missing.jsonl: no such file"),
        (["report", "bad.toml"], "bad.toml:1: not a results row (not JSON: "),
        (["train", "--algo", "nope", "--env", "Kafka", "--episodes", "5"], "learner 'nope'"),
        (["train", "--algo", "cooperative_q", "--env", "Kafka"], "budget: give exactly one"),
        (
            ["train", "--algo", "cooperative_q", "--env", "Kafka", "--generations", "5"],
            "not ['generations']",
        ),
        (
            [
                "train",
                "--algo",
                "cooperative_q",
                "--env",
                "Kafka",
                "-o",
                "zones",
                "5",
                "--episodes",
                "5",
            ],
            "zones",
        ),
        (["optimal", "--env", "Nope"], "not a preset"),
        (["optimal", "--env", "Kafka", "-o", "p_fail", "-0.5"], "p_fail"),
        (["optimal", "--env", "Kafka", "--init", "XYZXYZ"], "--init"),
        (
            ["optimal", "--env", "HexapodGait", "-o", "n_pairs", "5", "-o", "zones", "4"],
            "no exact optimum: this variant has 1048576 joint states x 1024 joint actions",
        ),
        (["show", "missing.json"], "missing.json: no such file"),
        (["show", "bad.toml", "--env", "Kafka"], "not a controller file"),
        (["show", "bad.toml"], "not a controller file (not JSON"),  # before its missing run.json
    ],
)
def test_bad_input_is_a_clear_error_and_exit_status_2(tmp_path, monkeypatch, capsys, argv, message):
    monkeypatch.chdir(tmp_path)
    for name, text in BAD_TOML.items():
        (tmp_path / name).write_text(text)
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert f"hexapod {argv[0]}: error:" in err and message in err
    assert not (tmp_path / "results.jsonl").exists()


@pytest.mark.parametrize(
    "argv",
    [
        ["sweep", "--n-seeds", "0"],
        ["sweep", "--seed", "-1"],
        ["sweep", "--executor", "dask"],
        ["sweep", "--colour", "red"],
        ["train", "ga", "--env", "Kafka"],  # the learner is --algo
        ["optimal", "--env", "Kafka", "--steps", "8"],  # the diagram's width is --gait-steps
        ["frobnicate"],
    ],
)
def test_bad_flags_are_rejected_by_argparse_with_status_2(argv, capsys):
    with pytest.raises(SystemExit) as done:
        main(argv)
    assert done.value.code == 2
    assert "error:" in capsys.readouterr().err


def test_a_bad_flag_in_a_real_process(tmp_path):
    (tmp_path / "bad.toml").write_text(BAD_TOML["bad.toml"])
    for args, message in (
        (["sweep", "--config", "bad.toml"], "bad.toml: not valid TOML"),
        (["sweep", "--episodes", "many"], "expected an integer >= 1, got 'many'"),
    ):
        result = hexapod(*args, cwd=tmp_path)
        assert result.returncode == 2 and message in result.stderr
        assert "Traceback" not in result.stderr


def test_the_physics_presets_are_in_the_help_and_in_the_error(capsys):
    with pytest.raises(SystemExit):
        main(["sweep", "--help"])
    assert "KafkaPhysics, CrusePhysics, HexapodGaitPhysics" in " ".join(
        capsys.readouterr().out.split()
    )
    assert main(["sweep", "--env", "Kafkaphysics", "--episodes", "5"]) == 2
    err = capsys.readouterr().err
    assert "body (KafkaPhysics, CrusePhysics, HexapodGaitPhysics, " in err and err.count("\n") == 1
