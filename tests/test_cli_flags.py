"""One flag, one meaning (docs/design.md §1.1): wherever a flag of a ``hexapod`` subcommand
appears, it has the destination, the kind of action, the parsing and the meaning the table below
gives it, its help saying so; no two flags of the table mean the same."""

import argparse
from dataclasses import dataclass

import pytest

from benchmarks.cli import build_parser


@dataclass(frozen=True)
class Meaning:
    """What a flag means, the phrase every help of it says that in, and its destinations (one,
    or a sweep's plural beside a single run's)."""

    meaning: str
    phrase: str
    dests: tuple[str, ...]


MEANINGS = {
    "--address": Meaning("the Ray cluster to connect to", "ray", ("address",)),
    "--algo": Meaning(
        "the learners, by registered name or 'module:Class' (a sweep's several, one trained)",
        "module:Class",
        ("algo", "algos"),
    ),
    "--check": Meaning("compare, write nothing", "write nothing", ("check",)),
    "--confidence": Meaning("the bootstrap intervals' level", "interval", ("confidence",)),
    "--config": Meaning("a TOML file of sweep keys", "TOML", ("config",)),
    "--curve-points": Meaning(
        "points the learning curve is kept as", "learning curve", ("curve_points",)
    ),
    "--dry-run": Meaning("list what would run, run nothing", "run nothing", ("dry_run",)),
    "--env": Meaning("the environment: a preset, its body or an id", "environment", ("env",)),
    "--episodes": Meaning("a training budget in episodes", "budget in episodes", ("episodes",)),
    "--eval-rollouts": Meaning(
        "greedy rollouts averaged in the evaluation", "rollouts", ("eval_rollouts",)
    ),
    "--eval-steps": Meaning("steps of each evaluation rollout", "rollout", ("eval_steps",)),
    "--executor": Meaning("where a sweep's runs execute", "where runs execute", ("executor",)),
    "--format": Meaning("the exported controller's format", "JSON", ("format",)),
    "--gait-steps": Meaning("columns of the gait diagram", "gait diagram", ("gait_steps",)),
    "--generations": Meaning(
        "a training budget in generations", "budget in generations", ("generations",)
    ),
    "--init": Meaning("the gait diagram's initial zones", "initial zones", ("init",)),
    "--learner-option": Meaning(
        "a keyword of the learner's constructor", "learner's constructor", ("learner_option",)
    ),
    "--metrics": Meaning("the metrics of the summary tables", "metrics", ("metrics",)),
    "--n-seeds": Meaning("how many seeds per learner (setting)", "seeds per", ("n_seeds",)),
    "--no-batch": Meaning("run each run alone, not batched over seeds", "batched", ("no_batch",)),
    "--option": Meaning(
        "an env option: a keyword of the env and its value", "env option", ("option",)
    ),
    "-o": Meaning("an env option: a keyword of the env and its value", "env option", ("option",)),
    "--out": Meaning("the output directory", "output directory", ("out",)),
    "--physics": Meaning("a GIF of the controller on the MuJoCo body", "MuJoCo body", ("physics",)),
    "--quick": Meaning("a smaller effort, rougher figures", "smaller effort", ("quick",)),
    "--readme": Meaning("the README to make or check", "README", ("readme",)),
    "--results": Meaning("the results file read or written", "results", ("results",)),
    "--retry-failed": Meaning("run the failed runs again", "failed", ("retry_failed",)),
    "--seed": Meaning("the seed the command's randomness derives from", "seed", ("seed",)),
    "--skip-bad-rows": Meaning("go on past bad rows of a results file", "bad", ("skip_bad_rows",)),
    "--skip-pettingzoo-benchmark": Meaning(
        "leave out PettingZoo's performance benchmark",
        "performance_benchmark",
        ("skip_pettingzoo_benchmark",),
    ),
    "--skip-physics": Meaning("leave out the MuJoCo body's rows", "MuJoCo", ("skip_physics",)),
    "--smoke": Meaning("an effort of seconds, for tests", "effort of seconds", ("smoke",)),
    "--steps": Meaning("a training budget in env steps", "budget in env steps", ("steps",)),
    "--vary": Meaning("env options a sweep varies, in product", "Env options", ("vary",)),
    "--with": Meaning("opt-in experiments to run too", "opt-in experiments", ("with_ids",)),
    "--workers": Meaning("how many processes (runs at once) work", "processes", ("workers",)),
    "--zipped": Meaning("env options a sweep varies together", "vary together", ("zipped",)),
}
"""Every flag of every subcommand, by option string, with its one meaning."""

PROBES = ("0", "1", "3", "-1", "2.5", "x", "Kafka", "")
"""Arguments each flag's parser is tried on: two uses of one flag parse them alike."""


def flag_uses() -> dict[str, list[tuple[str, argparse.Action]]]:
    """Each option string of every subcommand, with the (subcommand, action) pairs using it."""
    parser = build_parser()
    commands = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    uses: dict[str, list[tuple[str, argparse.Action]]] = {}
    for name, command in commands.choices.items():
        for action in command._actions:
            if action.dest != "help":
                for flag in action.option_strings:
                    uses.setdefault(flag, []).append((name, action))
    return uses


def parsing(action: argparse.Action) -> tuple:
    """How ``action`` parses each of :data:`PROBES`: its value or the error's type."""
    if action.type is None:
        return ("str",)
    outcomes = []
    for probe in PROBES:
        try:
            outcomes.append(repr(action.type(probe)))
        except (ValueError, TypeError, argparse.ArgumentTypeError) as error:
            outcomes.append(type(error).__name__)
    return tuple(outcomes)


USES = flag_uses()


def test_every_flag_of_every_subcommand_has_one_meaning_in_the_table():
    assert len(USES) > 30 and any(len(uses) > 4 for uses in USES.values())
    assert sorted(set(USES) - set(MEANINGS)) == []
    assert sorted(set(MEANINGS) - set(USES)) == []  # no meaning kept for a flag gone


def test_no_two_flags_mean_the_same():
    long_flags = {flag: m.meaning for flag, m in MEANINGS.items() if flag.startswith("--")}
    meanings = list(long_flags.values())
    assert sorted({m for m in meanings if meanings.count(m) > 1}) == []


@pytest.mark.parametrize("flag", sorted(USES))
def test_a_flag_has_one_destination_action_parsing_and_meaning(flag):
    meaning, uses = MEANINGS[flag], USES[flag]
    assert {action.dest for _, action in uses} <= set(meaning.dests)
    assert len({type(action) for _, action in uses}) == 1, [(n, type(a)) for n, a in uses]
    assert len({parsing(action) for _, action in uses}) == 1, [n for n, _ in uses]
    unsaid = [name for name, action in uses if meaning.phrase.lower() not in action.help.lower()]
    assert unsaid == [], f"{flag}: the help of {unsaid} does not say {meaning.phrase!r}"
