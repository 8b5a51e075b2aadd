"""Export a saved controller for the robot: C99 source, or its plain tables as JSON.

--format c writes, to --out:

    hexapod_controller.h  the variant (legs, zones, actions, coupling), the agent order, index
                          names (HEXAPOD_L1, HEXAPOD_ZONE_A, HEXAPOD_ADVANCE, ...) and
                          void hexapod_step(const uint8_t zones[], uint8_t actions[])
    hexapod_controller.c  the lookup tables (const uint8_t; legs that share a table share one)
                          and hexapod_step: the joint zones in agent order in, every leg's basis
                          behaviour out, each leg reading only the legs it is coupled to

--format json writes hexapod_controller.json: the same tables, and per leg the table it looks up
and the legs it reads, in order, with their radix (format hexapod-gaits/exported-controller).

The controller is a controller.json written by train. Its env is the one in the run.json beside
it, unless --env (and its --option) name another variant of the same robot. Exports hold at most
2**20 table entries (1 MiB): any sparse coupling, full coupling up to 5 pairs on 3 zones or 4
pairs on 4 zones.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from benchmarks.commands.common import add_controller, output_directory, saved_controller

HELP = "a saved controller as C99 source (or JSON tables) for the robot"
FORMATS = ("c", "json")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_controller(parser)
    parser.add_argument(
        "--format", choices=FORMATS, default="c", help="C99 header and source, or JSON tables"
    )
    parser.add_argument(
        "--out", metavar="DIR", help="output directory (default: the controller's directory)"
    )


def run(args: argparse.Namespace) -> int:
    from agents import c_export, export

    files, write = {
        "c": (c_export.FILES, c_export.export_c),
        "json": ((export.JSON_FILE,), export.export_json),
    }[args.format]
    out = output_directory(args.out or Path(args.controller).parent, "--out", files)
    controller, model, description, _ = saved_controller(args, "export")
    for path in write(controller, model, out, description):
        print(f"wrote {path}")
    return 0
