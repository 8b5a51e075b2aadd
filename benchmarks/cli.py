"""The ``hexapod`` command: one subcommand per module of :mod:`benchmarks.commands`.

A command module has a docstring (its ``--help`` description), ``HELP`` (its line in
``hexapod --help``), ``add_arguments(parser)`` and ``run(args) -> int``, and may have
``epilog() -> str`` (the end of its ``--help``, made only when help is shown); adding a command is
adding its module and its name to :data:`benchmarks.commands.COMMANDS`.

On Linux without a display, MuJoCo renders through EGL (``MUJOCO_GL=egl``) unless ``MUJOCO_GL``
says otherwise.

Exit status: 0 on success, 2 for bad input (an option argparse or the command rejects, a missing,
malformed or unwritable file, a full disk: the message names it), 1 when the work itself failed
(a run raised),
130 when interrupted, 141 when standard output was closed early (``hexapod show ... | head -1``:
the command stops quietly, as one killed by SIGPIPE would).
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
import warnings
from collections.abc import Callable, Sequence

from benchmarks.commands import COMMANDS

INPUT_ERRORS = (
    ValueError,
    FileNotFoundError,
    FileExistsError,
    IsADirectoryError,
    NotADirectoryError,
    PermissionError,
)

CLOSED_STDOUT = 141
"""The exit status when standard output is closed early (128 + SIGPIPE, as the shell reports a
process that SIGPIPE ended)."""


class HelpFormatter(argparse.RawDescriptionHelpFormatter):
    """Keeps the description's paragraphs; shows the defaults that say something."""

    def _get_help_string(self, action: argparse.Action) -> str:
        text = action.help or ""
        default = action.default
        silent = default is None or default is False or default == []
        if silent or default is argparse.SUPPRESS or not action.option_strings:
            return text
        return text if "%(default)" in text else f"{text} (default: %(default)s)"


class CommandParser(argparse.ArgumentParser):
    """A subcommand's parser, whose ``--help`` ends with its module's ``epilog()`` (made when the
    help is shown: it may import what the command's other uses need not)."""

    epilog_of: Callable[[], str] | None = None

    def format_help(self) -> str:
        if self.epilog_of is not None:
            self.epilog = self.epilog_of()
        return super().format_help()


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="hexapod",
        description="Benchmarks of learners on the treadmill hexapod: sweeps, reports, training "
        "one learner, the exact optimum, the gait of a controller, a controller for the robot.",
        epilog="Run 'hexapod COMMAND --help' for the options of a command.",
    )
    commands = parser.add_subparsers(
        dest="command", required=True, metavar="COMMAND", parser_class=CommandParser
    )
    for name in COMMANDS:
        module = importlib.import_module(f"benchmarks.commands.{name}")
        sub = commands.add_parser(
            name, help=module.HELP, description=module.__doc__, formatter_class=HelpFormatter
        )
        sub.epilog_of = getattr(module, "epilog", None)
        module.add_arguments(sub)
        sub.set_defaults(handler=module.run)
    return parser


def headless_rendering_default() -> None:
    """Set ``MUJOCO_GL=egl`` unless set, on Linux without a display: what a command that draws the
    MuJoCo body needs there (MuJoCo reads it once, when first imported)."""
    if sys.platform.startswith("linux") and not (
        os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")
    ):
        os.environ.setdefault("MUJOCO_GL", "egl")


def one_line_warnings() -> None:
    """Show warnings as ``hexapod: warning: MESSAGE``, one line each (a broken learner plug-in's
    warning is for the user, not a traceback)."""

    def show(message, category, filename, lineno, file=None, line=None) -> None:
        print(f"hexapod: warning: {message}", file=file or sys.stderr)

    warnings.showwarning = show


def main(argv: Sequence[str] | None = None) -> int:
    """Parse ``argv`` (the process's arguments by default), run the command, return its status."""
    headless_rendering_default()
    one_line_warnings()
    try:
        parser = build_parser()
        args = parser.parse_args(argv)
        try:
            status = int(args.handler(args) or 0)
        except INPUT_ERRORS as error:
            print(f"hexapod {args.command}: error: {error}", file=sys.stderr)
            return 2
        except BrokenPipeError:
            raise
        except OSError as error:  # a file that cannot be written: a full disk, a lost mount
            print(f"hexapod {args.command}: error: {error}", file=sys.stderr)
            return 2
        except RuntimeError as error:
            print(f"hexapod {args.command}: failed: {error}", file=sys.stderr)
            return 1
        except KeyboardInterrupt:
            print(f"hexapod {args.command}: interrupted", file=sys.stderr)
            return 130
        sys.stdout.flush()  # a closed pipe shows here, not at exit
        return status
    except BrokenPipeError:
        _silence_stdout()
        return CLOSED_STDOUT


def _silence_stdout() -> None:
    """Point standard output at /dev/null, so that the interpreter's last flush of what is still
    buffered for the closed pipe raises nothing."""
    try:
        fd = sys.stdout.fileno()
    except (AttributeError, OSError, ValueError):  # not a file (a test's capture)
        return
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, fd)
    os.close(devnull)


if __name__ == "__main__":
    sys.exit(main())
