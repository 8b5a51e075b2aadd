"""The subcommands of ``hexapod``, one module each (see :mod:`benchmarks.cli`)."""

COMMANDS = (
    "reproduce",
    "readme",
    "sweep",
    "report",
    "train",
    "optimal",
    "show",
    "export",
    "throughput",
)
"""Subcommand names, in ``hexapod --help`` order; the module of each is its name here."""
