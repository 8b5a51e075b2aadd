"""Run mutmut over the cores one module at a time and print each module's mutation score.

mutmut's shared options are ``[tool.mutmut]`` in ``pyproject.toml``, the modules and the test files
that pin each ``[tool.hexapod.mutation]`` (with ``tests/<package>/test_mutation_<stem>.py`` where
it exists). Each module runs in its own ``.mutation/<stem>/`` (the packages linked in, a
``pyproject.toml`` whose ``[tool.mutmut]`` mutates that module alone with its tests): mutmut copies
the packages into its ``mutants/``, records which of the tests cover each function, and runs only
those on each mutant of it. Mutants accepted as equivalent (no behaviour tells them from the
original) are listed, each with its reason, in ``docs/mutation-equivalents.md`` as lines ``-
`MUTANT_NAME`: reason``; they count neither as killed nor as survivors.

Usage (from the repository root, in a venv with the ``mutation`` extra)::

    python -m benchmarks.mutation [--workers 2] [--module zones ...] [--survivors | --report-only]

``--survivors`` tests again only the mutants the last run left (after a new test: a kill stays a
kill when tests are added, so the score is the full run's).

Exit status 0 when every module run reaches ``--floor`` (90 %), 1 otherwise, 2 on a bad option.
"""

from __future__ import annotations

import argparse
import json
import re
import subprocess
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

ROOT = Path(__file__).resolve().parent.parent
SCRATCH = ROOT / ".mutation"
LINKED = ("hexapod_envs", "agents", "benchmarks", "tests")
"""What each module's scratch folder links to from the repository."""
EQUIVALENTS = ROOT / "docs" / "mutation-equivalents.md"
KILLED = {1, 3, 36, 37, -24, 24, 152, 255}
"""mutmut's exit codes of a mutant the tests (or a time-out) caught."""


@dataclass
class Score:
    """The outcome of one module's mutants."""

    module: str
    killed: int
    equivalent: int
    survivors: list[str]
    untested: list[str]
    killed_equivalents: list[str]
    """Listed as equivalent but killed by a test: counted killed, and the list's entry is stale."""

    @property
    def judged(self) -> int:
        """The mutants that count: every one but the accepted equivalents."""
        return self.killed + len(self.survivors) + len(self.untested)

    @property
    def counts(self) -> tuple[int, int, int, int]:
        """Return the mutants killed, accepted as equivalent, surviving and untested."""
        return self.killed, self.equivalent, len(self.survivors), len(self.untested)

    @property
    def percent(self) -> float:
        """The share of the counted mutants killed, in percent."""
        return 100.0 * self.killed / self.judged if self.judged else 100.0


def modules() -> dict[str, list[str]]:
    """Return each module's file and its test files, from ``[tool.hexapod.mutation]``, in its
    order."""
    table = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["hexapod"]["mutation"]
    own = {
        path: f"tests/{Path(path).parts[0]}/test_mutation_{Path(path).stem}.py" for path in table
    }
    return {
        path: [*tests, *([own[path]] if (ROOT / own[path]).exists() else [])]
        for path, tests in table.items()
    }


def accepted_equivalents() -> set[str]:
    """Return the names of the mutants ``docs/mutation-equivalents.md`` accepts as equivalent."""
    if not EQUIVALENTS.exists():
        return set()
    return set(re.findall(r"^- `([^`]+)`:", EQUIVALENTS.read_text(), flags=re.MULTILINE))


def dotted(path: str) -> str:
    """Return the module name of the file ``path``: ``hexapod_envs/zones.py`` is
    ``hexapod_envs.zones``."""
    return path.removesuffix(".py").replace("/", ".")


def scratch(path: str) -> Path:
    """Return the folder that one module's mutmut run works in."""
    return SCRATCH / Path(path).stem


def prepare(path: str, tests: list[str]) -> Path:
    """Lay out the scratch folder of one module: links to the packages and the tests, and the
    project's ``pyproject.toml`` with a ``[tool.mutmut]`` for that module alone."""
    where = scratch(path)
    where.mkdir(parents=True, exist_ok=True)
    for name in LINKED:
        link = where / name
        if not link.is_symlink():
            link.symlink_to(ROOT / name)
    text = (ROOT / "pyproject.toml").read_text()
    own = "\n".join(
        [
            f"only_mutate = {json.dumps([path])}",
            f"pytest_add_cli_args_test_selection = {json.dumps(tests)}",
        ]
    )
    (where / "pyproject.toml").write_text(
        text.replace("[tool.mutmut]\n", f"[tool.mutmut]\n{own}\n", 1)
    )
    return where


def score(path: str, equivalents: set[str]) -> Score:
    """Read one module's results from its run's ``mutants/<path>.meta``."""
    meta = scratch(path) / "mutants" / f"{path}.meta"
    codes = json.loads(meta.read_text())["exit_code_by_key"] if meta.exists() else {}
    killed, equivalent, survivors, untested, stale = 0, 0, [], [], []
    for name, code in sorted(codes.items()):
        if code in KILLED:
            killed += 1
            if name in equivalents:
                stale.append(name)
        elif name in equivalents:
            equivalent += 1
        elif code in (33, 5, None):  # no test covers it, or it was not run
            untested.append(name)
        else:
            survivors.append(name)
    return Score(dotted(path), killed, equivalent, survivors, untested, stale)


def table_row(label: str, counts: Sequence[int], score: str, seconds: float) -> str:
    """Return one line of the printed table: a module's (or the total's) counts (as
    :attr:`Score.counts`), score and time."""
    killed, equivalent, survivors, untested = counts
    columns = f"{killed:>7} {equivalent:>6} {survivors:>5} {untested:>8} {score:>7}"
    return f"{label:<32} {columns} {seconds:.0f}s"


def run(path: str, tests: list[str], workers: int, names: list[str] | None = None) -> float:
    """Run mutmut (under ``nice``) over the mutants ``names`` of one module (all if None); return
    its wall time in s."""
    start = time.perf_counter()
    command = ["nice", sys.executable, "-m", "mutmut", "run", "--max-children", str(workers)]
    names = [f"{dotted(path)}.*"] if names is None else names
    done = subprocess.run([*command, *names], cwd=prepare(path, tests), check=False)
    if done.returncode:
        print(f"mutmut stopped on {path} (exit status {done.returncode}): see its output above")
    return time.perf_counter() - start


def main(argv: list[str] | None = None) -> int:
    """Run the modules asked for (all by default) and print the table of their scores."""
    parser = argparse.ArgumentParser(prog="python -m benchmarks.mutation", description=__doc__)
    parser.add_argument("--workers", type=int, default=2, help="mutants tested at once")
    parser.add_argument("--module", action="append", help="a module's file stem (repeatable)")
    parser.add_argument("--floor", type=float, default=90.0, help="the score each must reach")
    again = parser.add_mutually_exclusive_group()
    again.add_argument("--report-only", action="store_true", help="read the last results only")
    again.add_argument("--survivors", action="store_true", help="rerun what the last run left")
    args = parser.parse_args(argv)
    table = modules()
    paths = list(table)
    if args.module:
        stems = {Path(p).stem: p for p in paths}
        unknown = [m for m in args.module if m not in stems]
        if unknown:
            parser.error(f"--module {unknown[0]!r} is not one of {sorted(stems)}")
        paths = [stems[m] for m in args.module]
    if args.workers < 1:
        parser.error(f"--workers must be at least 1, got {args.workers}")
    equivalents = accepted_equivalents()
    seconds = {}
    for path in paths:
        left = score(path, equivalents)
        if args.report_only or (args.survivors and not left.survivors + left.untested):
            seconds[path] = 0.0
        else:
            names = left.survivors + left.untested if args.survivors else None
            seconds[path] = run(path, table[path], args.workers, names)
    scores = [score(p, equivalents) for p in paths]
    head = ("module", "killed", "equiv", "surv", "untested", "score")
    print("\n{:<32} {:>7} {:>6} {:>5} {:>8} {:>7} time".format(*head))
    for path, s in zip(paths, scores, strict=True):
        print(table_row(s.module, s.counts, f"{s.percent:.1f}%", seconds[path]))
    totals = [sum(column) for column in zip(*(s.counts for s in scores), strict=True)]
    print(table_row("all", totals, "", sum(seconds.values())))
    for s in scores:
        for name in s.survivors + s.untested:
            print(f"  left: {name}")
        for name in s.killed_equivalents:
            print(
                f"  killed, yet listed as equivalent (a stale entry of {EQUIVALENTS.name}): {name}"
            )
    return 0 if all(s.percent >= args.floor for s in scores) else 1


if __name__ == "__main__":
    sys.exit(main())
