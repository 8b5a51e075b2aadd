"""Write the README's figures of a reproduction from its results.json, or check them.

Every number README.md quotes from a reproduction lies between marker comments
(<!-- reproduction: NAME --> ... <!-- /reproduction: NAME -->); this command makes each block
again from --results (docs/results.json: the full reproduction's, `hexapod reproduce`) and
rewrites README.md in place. With --check it writes nothing: it exits 1 with a diff where the
README disagrees with the results, 0 where it agrees.
"""

from __future__ import annotations

import argparse
import difflib
import json
import sys
from pathlib import Path

HELP = "the README's tables of a reproduction, from its results.json (or --check them)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    for flag, default, what in (
        ("--results", "docs/results.json", "a reproduction's results.json"),
        ("--readme", "README.md", "the README"),
    ):
        parser.add_argument(flag, default=default, metavar="FILE", help=what)
    parser.add_argument(
        "--check",
        action="store_true",
        help="write nothing; exit 1 with a diff if the README disagrees with the results",
    )


def run(args: argparse.Namespace) -> int:
    from benchmarks.files import write_text
    from benchmarks.reproduce.readme import rewrite

    results, readme = Path(args.results), Path(args.readme)
    for option, path in (("--results", results), ("--readme", readme)):
        if not path.is_file():
            raise ValueError(f"{option}: no file {str(path)!r}")
    try:
        data = json.loads(results.read_text())
    except json.JSONDecodeError as error:
        raise ValueError(f"--results: {str(results)!r} is not JSON ({error})") from None
    old = readme.read_text()
    new = rewrite(old, data)
    if args.check:
        if new == old:
            return 0
        diff = difflib.unified_diff(
            old.splitlines(keepends=True),
            new.splitlines(keepends=True),
            f"{readme} (as it is)",
            f"{readme} (from {results})",
        )
        sys.stdout.writelines(diff)
        print(f"hexapod readme: {readme} disagrees with {results}", file=sys.stderr)
        return 1
    if new != old:
        write_text(readme, new)
    return 0
