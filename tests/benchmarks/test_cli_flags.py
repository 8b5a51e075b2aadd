"""One flag, one meaning (docs/design.md §1.1): wherever a flag of a ``hexapod`` subcommand
appears, it has the destination, the kind of action, the parsing and the meaning the table below
gives it, its help saying so; no two flags of the table mean the same."""

import argparse
from dataclasses import dataclass

import pytest

from benchmarks.cli import build_parser

TABLE = """
--address | address | ray | the Ray cluster to connect to
--algo | algo algos | module:Class | learners by name or class (one or a sweep's several)
--check | check | write nothing | compare what is there, writing nothing
--confidence | confidence | interval | the level of bootstrap intervals
--config | config | TOML | a TOML file of sweep keys
--curve-points | curve_points | learning curve | how many points keep the learning curve
--dry-run | dry_run | run nothing | list what would run and run none of it
--env | env | environment | the environment: a preset, its body, an id
--episodes | episodes | budget in episodes | a training budget in episodes
--eval-rollouts | eval_rollouts | rollouts | greedy rollouts the evaluation averages
--eval-steps | eval_steps | rollout | steps of each evaluation rollout
--executor | executor | where runs execute | where a sweep's runs execute
--format | format | JSON | the exported controller's format
--gait-steps | gait_steps | gait diagram | columns of the gait diagram
--generations | generations | budget in generations | a training budget in generations
--init | init | initial zones | the gait diagram's initial zones
--learner-option | learner_option | learner's constructor | a keyword of the learner's constructor
--metrics | metrics | metrics | the summary tables' metrics
--n-seeds | n_seeds | seeds per | how many seeds each learner (setting) runs
--no-batch | no_batch | batched | each run alone, not batched over seeds
--only | only_ids | only these experiments | only the experiments named, and what they need
-o --option | option | env option | an env option: the env's keyword and value
--out | out | output directory | the output directory
--physics | physics | MuJoCo body | a GIF of the controller on the MuJoCo body
--quick | quick | smaller effort | a smaller effort with rougher figures
--readme | readme | README | the README made or checked
--results | results | results | the results file read or written
--retry-failed | retry_failed | failed | the failed runs run again
--seed | seed | seed | the seed the command's randomness derives from
--skip-bad-rows | skip_bad_rows | bad | going on past bad rows of a results file
--skip-pettingzoo-benchmark | skip_pettingzoo_benchmark | pettingzoo | its timing left out
--skip-physics | skip_physics | MuJoCo | the MuJoCo body's rows left out
--smoke | smoke | effort of seconds | an effort of seconds, for tests
--steps | steps | budget in env steps | a training budget in env steps
--vary | vary | Env options | env options a sweep varies in product
--with | with_ids | opt-in experiments | opt-in experiments run too
--workers | workers | processes | how many processes (runs at once) work
--zipped | zipped | vary together | env options a sweep varies together
"""
"""Every flag of every subcommand: its option strings, destinations (one, or a sweep's plural
beside a single run's), the phrase every help of it says, and its one meaning."""


@dataclass(frozen=True)
class Meaning:
    """A row of :data:`TABLE`."""

    meaning: str
    phrase: str
    dests: tuple[str, ...]


def meanings() -> dict[str, Meaning]:
    """:data:`TABLE` by option string."""
    rows = {}
    for line in TABLE.strip().splitlines():
        flags, dests, phrase, meaning = (cell.strip() for cell in line.split("|"))
        rows.update(dict.fromkeys(flags.split(), Meaning(meaning, phrase, tuple(dests.split()))))
    return rows


MEANINGS = meanings()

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
    rows = [line.split("|")[-1].strip() for line in TABLE.strip().splitlines()]
    assert sorted({m for m in rows if rows.count(m) > 1}) == []


@pytest.mark.parametrize("flag", sorted(USES))
def test_a_flag_has_one_destination_action_parsing_and_meaning(flag):
    meaning, uses = MEANINGS[flag], USES[flag]
    assert {action.dest for _, action in uses} <= set(meaning.dests)
    assert len({type(action) for _, action in uses}) == 1, [(n, type(a)) for n, a in uses]
    assert len({parsing(action) for _, action in uses}) == 1, [n for n, _ in uses]
    unsaid = [name for name, action in uses if meaning.phrase.lower() not in action.help.lower()]
    assert unsaid == [], f"{flag}: the help of {unsaid} does not say {meaning.phrase!r}"
