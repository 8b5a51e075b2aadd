"""A lookup-table controller as C99 source for the robot: a header and a source file.

The source holds the tables as ``const uint8_t`` arrays (legs that share a table share one array)
and ``void hexapod_step(const uint8_t zones[], uint8_t actions[])``: the joint zones in agent order
in, every leg's basis behaviour out, each leg reading only the legs it is coupled to, in its
egocentric order (:mod:`agents.export` gives the lookup). The header documents the variant, the
agent order and the function's contract, and names every index (``HEXAPOD_L1``,
``HEXAPOD_ZONE_A``, ``HEXAPOD_ADVANCE``, ...). Only ``<stdint.h>`` is needed; the code compiles
warning-free under ``-std=c99 -Wall -Wextra -pedantic`` (the tests compile it).
"""

from __future__ import annotations

import re
import textwrap
from pathlib import Path

from agents.controller import LookupTableController
from agents.export import FAULT_TEXT, FOOT_TEXT, ExportedController
from hexapod_envs.files import write_atomically
from hexapod_envs.model import HexapodModel

HEADER = "hexapod_controller.h"
SOURCE = "hexapod_controller.c"
FILES = (HEADER, SOURCE)
"""The files :func:`export_c` writes in its output directory."""

ORDER = (
    "its egocentric order: itself, its contralateral partner, the other legs of its side front "
    "to rear, the other legs of the other side front to rear"
)
WIDTH = 100
"""Columns of the generated code."""
_IDENTIFIER = re.compile(r"[A-Za-z0-9_]+")


def _safe(text: str) -> str:
    """Free text (a table key, a file name) that cannot close the C comment it is put in."""
    return text.replace("*/", "* /")


def _comment(lines: list[str]) -> str:
    """A C block comment of ``lines``, each wrapped to :data:`WIDTH` columns (continued two
    spaces further in than it starts)."""
    wrapped = []
    for line in lines:
        indent = " " * (len(line) - len(line.lstrip()) + 2)
        wrapped += textwrap.wrap(_safe(line), WIDTH - 3, subsequent_indent=indent) or [""]
    return "/*\n" + "".join(f" * {line}".rstrip() + "\n" for line in wrapped) + " */\n"


def _names(keys: list[str], prefix: str) -> dict[str, str]:
    """C identifiers ``prefix + key``; where a key is no identifier, ``prefix + index`` for all."""
    if all(_IDENTIFIER.fullmatch(key) for key in keys):
        return {key: prefix + key for key in keys}
    return {key: f"{prefix}{i}" for i, key in enumerate(keys)}


def _wrapped(items: list[str], indent: str, head: str = "", tail: str = "") -> list[str]:
    """``head + items joined + tail`` over lines of at most :data:`WIDTH` columns."""
    lines, line = [], indent + head
    for i, item in enumerate(items):
        piece = item + (tail if i == len(items) - 1 else "")
        if len(line) + len(piece) > WIDTH and line.strip():
            lines.append(line.rstrip())
            line = indent + "    "
        line += piece
    return [*lines, line]


def header_text(exported: ExportedController) -> str:
    """Return the text of :data:`HEADER`."""
    variant, legs = exported.variant, exported.legs
    agents, zones = variant.agents, variant.zones
    zone_ids = _names(list(zones), "")
    names = [name for name, _ in variant.actions]
    if names == [f"goto_{zone}" for zone in zones]:
        action_macros = [f"HEXAPOD_GOTO_{zone_ids[z]}" for z in zones]
    else:
        action_macros = [f"HEXAPOD_{name.upper()}" for name in names]
    width = max(len(name) for name, _ in variant.actions)
    lines = [
        f"{HEADER}: a lookup-table (cellular automaton) controller for the {len(agents)} legs of "
        "a hexapod robot, exported by hexapod-gaits (hexapod export)"
        + (f" from {exported.source}." if exported.source else ".")
        + " Each leg looks up its basis behaviour in a table indexed by the zones of the legs it "
        "is coupled to; hexapod_step does so for every leg. Generated: edit the controller, not "
        "this file.",
        "",
        f"Legs: {len(agents)} ({variant.n_pairs} pairs), in agent order: {' '.join(agents)}",
        f"  (a leg's index in zones[] and actions[]: HEXAPOD_{agents[0]} ... HEXAPOD_{agents[-1]})",
        f"Zones: {variant.n_zones}, indices in cycle order {' -> '.join([*zones, zones[0]])}:",
        *(f"  {i} {zone}  {FOOT_TEXT[variant.feet[i]]}" for i, zone in enumerate(zones)),
        f"Actions: the {variant.basis} basis, {len(variant.actions)} basis behaviours:",
        *(f"  {i} {name:<{width}}  {text}" for i, (name, text) in enumerate(variant.actions)),
        f"Coupling: {variant.coupling}. Each leg reads these legs, in this order ({ORDER}):",
        *(f"  {leg.agent:<3} reads {' '.join(agents[j] for j in leg.reads)}" for leg in legs),
        "Tables (legs sharing a table share one const array):",
        *(
            f"  {key}: {exported.tables[key].size} entries, for {' '.join(exported.legs_of(key))}"
            for key in exported.tables
        ),
        "  A leg's entry for the zones z[0..K-1] of the K legs it reads, in the order above, is at "
        f"index z[0]*{variant.n_zones}^(K-1) + z[1]*{variant.n_zones}^(K-2) + ... + z[K-1] (its "
        "own zone most significant).",
    ]
    faults = variant.faults.items()
    if faults:
        lines.append("Faults of the variant (the controller still gives these legs an action):")
        lines += [f"  {leg} {fault}: the leg {FAULT_TEXT[fault]}" for leg, fault in faults]
    contract = [
        "hexapod_step: every leg's basis behaviour in the joint zones.",
        "  zones    in: HEXAPOD_N_LEGS zone indices in agent order, each in [0, HEXAPOD_N_ZONES),",
        "           as the env's state() gives them. Not checked: a zone out of range reads",
        "           outside a table.",
        "  actions  out: HEXAPOD_N_LEGS basis behaviours in agent order, each in",
        "           [0, HEXAPOD_N_ACTIONS). It may be the zones array itself.",
        "Leg i's action depends only on the zones of the legs it reads (above). No state, no "
        "allocation, no I/O: reentrant, constant time.",
    ]
    defines = [
        f"#define HEXAPOD_N_PAIRS {variant.n_pairs}",
        f"#define HEXAPOD_N_LEGS {len(agents)}",
        f"#define HEXAPOD_N_ZONES {variant.n_zones}",
        f"#define HEXAPOD_N_ACTIONS {len(variant.actions)}",
        "",
        "/* Legs: indices into zones[] and actions[]. */",
        *(f"#define HEXAPOD_{agent} {i}" for i, agent in enumerate(agents)),
        "",
        "/* Zones: zone indices. */",
        *(f"#define HEXAPOD_ZONE_{zone_ids[z]} {i}" for i, z in enumerate(zones)),
        "",
        "/* Actions: basis behaviours. */",
        *(f"#define {macro} {i}" for i, macro in enumerate(action_macros)),
    ]
    return (
        _comment(lines)
        + "#ifndef HEXAPOD_CONTROLLER_H\n#define HEXAPOD_CONTROLLER_H\n\n#include <stdint.h>\n\n"
        + "\n".join(defines)
        + '\n\n#ifdef __cplusplus\nextern "C" {\n#endif\n\n'
        + _comment(contract)
        + "void hexapod_step(const uint8_t zones[], uint8_t actions[]);\n\n"
        + "#ifdef __cplusplus\n}\n#endif\n\n#endif /* HEXAPOD_CONTROLLER_H */\n"
    )


def source_text(exported: ExportedController) -> str:
    """Return the text of :data:`SOURCE`."""
    agents = exported.variant.agents
    arrays = _names(list(exported.tables), "table_")
    parts = [_comment([f"{SOURCE}: the lookup tables and hexapod_step; see {HEADER}."])]
    parts.append(f'#include "{HEADER}"\n')
    # A row of a table per zones of all but the last few legs read: as many entries as fit.
    zones, row = exported.variant.n_zones, 1
    while 3 * row * zones <= WIDTH - 4:
        row *= zones
    for key, table in exported.tables.items():
        rows = [", ".join(map(str, table[i : i + row].tolist())) for i in range(0, table.size, row)]
        parts.append(
            f"/* Table {_safe(key)} ({table.size} entries), for {' '.join(exported.legs_of(key))}; "
            f"{min(row, table.size)} a row. */\n"
            + f"static const uint8_t {arrays[key]}[{table.size}] = {{\n    "
            + ",\n    ".join(rows)
            + "\n};\n"
        )
    body = []
    for leg in exported.legs:
        # Past 2**16 entries an index needs more than C's 16-bit minimum unsigned int.
        suffix = "u" if exported.tables[leg.table].size <= 1 << 16 else "ul"
        terms = [
            f"zones[HEXAPOD_{agents[j]}]" if w == 1 else f"{w}{suffix} * zones[HEXAPOD_{agents[j]}]"
            for j, w in zip(leg.reads, leg.radix, strict=True)
        ]
        terms = [term + " + " for term in terms[:-1]] + terms[-1:]
        body.append(f"    /* {leg.agent} reads {' '.join(agents[j] for j in leg.reads)} */")
        body += _wrapped(terms, "    ", f"out[HEXAPOD_{leg.agent}] = {arrays[leg.table]}[", "];")
    parts.append(
        "void hexapod_step(const uint8_t zones[], uint8_t actions[])\n{\n"
        "    uint8_t out[HEXAPOD_N_LEGS]; /* every leg reads before any action is written */\n\n"
        + "\n".join(body)
        + "\n\n    for (int leg = 0; leg < HEXAPOD_N_LEGS; ++leg) {\n"
        "        actions[leg] = out[leg];\n    }\n}\n"
    )
    return "\n".join(parts)


def export_c(
    controller: LookupTableController,
    model: HexapodModel,
    out: str | Path,
    source: str | None = None,
) -> list[Path]:
    """Write ``controller`` on ``model``'s variant as C99 (:data:`HEADER` and :data:`SOURCE` in
    ``out``, atomically); returns the paths written. ``source`` (free text) says where the
    controller came from, in the header. ValueError as :meth:`ExportedController.of`."""
    exported = ExportedController.of(controller, model, source)
    texts = {HEADER: header_text(exported), SOURCE: source_text(exported)}
    paths = []
    for name, text in texts.items():
        data = text.encode()
        paths.append(write_atomically(Path(out) / name, lambda file, data=data: file.write(data)))
    return paths
