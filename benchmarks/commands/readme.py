"""Write the README's figures of reproductions from their results.json, or check them.

Every number README.md quotes from a reproduction lies between marker comments
(<!-- reproduction: NAME --> ... <!-- /reproduction: NAME -->); this command makes each block
again from --results and rewrites README.md in place. The results are docs/results.json (the
default full reproduction's, `hexapod reproduce`, which CI makes again) and, for each opt-in
experiment, docs/results-ID.json (`hexapod reproduce --only ID`). With --check it writes nothing:
it exits 1 with a diff where the README disagrees with the results, 0 where it agrees.
"""

from __future__ import annotations

import argparse
import difflib
import sys
from pathlib import Path

HELP = "the README's tables of a reproduction, from its results.json (or --check them)"


def default_results() -> list[str]:
    """docs/results.json, then docs/results-ID.json for every opt-in experiment."""
    from benchmarks.reproduce.experiments import EXPERIMENTS

    opt_in = [m.ID for m in EXPERIMENTS if getattr(m, "OPT_IN", False)]
    return ["docs/results.json", *(f"docs/results-{name}.json" for name in opt_in)]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--results",
        nargs="+",
        metavar="FILE",
        help="reproductions' results.json: a default run's, then one --only run's per opt-in "
        "experiment (default: docs/results.json, docs/results-ID.json)",
    )
    parser.add_argument("--readme", default="README.md", metavar="FILE", help="the README")
    parser.add_argument(
        "--check",
        action="store_true",
        help="write nothing; exit 1 with a diff if the README disagrees with the results",
    )


def run(args: argparse.Namespace) -> int:
    from benchmarks.files import write_text
    from benchmarks.reproduce.readme import combine, rewrite
    from hexapod_envs.files import read_json

    paths, readme = [Path(name) for name in args.results or default_results()], Path(args.readme)
    for option, path in [*(("--results", path) for path in paths), ("--readme", readme)]:
        if not path.is_file():
            raise ValueError(f"{option}: no file {str(path)!r}")
    runs = {str(path): read_json(path, "--results: a results.json") for path in paths}
    old = readme.read_text()
    new = rewrite(old, combine(runs))
    named = ", ".join(runs)
    if args.check:
        if new == old:
            return 0
        diff = difflib.unified_diff(
            old.splitlines(keepends=True),
            new.splitlines(keepends=True),
            f"{readme} (as it is)",
            f"{readme} (from {named})",
        )
        sys.stdout.writelines(diff)
        print(f"hexapod readme: {readme} disagrees with {named}", file=sys.stderr)
        return 1
    if new != old:
        write_text(readme, new)
    return 0
