"""A lookup-table controller as plain tables: what a robot needs, in a file any language reads.

:class:`ExportedController` is a :class:`~agents.controller.LookupTableController` on one hexapod
variant, reduced to what runs on the robot: per table its actions (one byte each); per leg which
table it looks up and which legs' zones index it, in the leg's egocentric order, with the radix.
In joint zones ``z`` (agent order, zone indices as the env's ``state()`` gives them) a leg's
basis behaviour is ``tables[leg.table][sum_k z[leg.reads[k]] * leg.radix[k]]``: its index
observation (:meth:`HexapodModel.observe_index`), so the controller's own action.

:func:`export_json` writes it as JSON (:data:`FORMAT`, version :data:`FORMAT_VERSION`) and
:meth:`ExportedController.load` reads it back; :mod:`agents.c_export` writes it as C99 source.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np

from agents.controller import LookupTableController
from hexapod_envs import basis as bases
from hexapod_envs import validation as check
from hexapod_envs.config import FAULTS, MAX_LEG_PAIRS
from hexapod_envs.files import naming_the_file, read_json, write_atomically
from hexapod_envs.model import HexapodModel
from hexapod_envs.morphology import Morphology
from hexapod_envs.zones import Discretization

FORMAT = "hexapod-gaits/exported-controller"
FORMAT_VERSION = 1
JSON_FILE = "hexapod_controller.json"
"""The file :func:`export_json` writes in its output directory."""

MAX_EXPORT_ENTRIES = 1 << 20
"""An export holds at most this many table entries in all (2**20, one byte each: 1 MiB of
tables). Sparse coupling keeps tables tiny at any size (a leg reads at most 4 legs: 256 entries a
table on 4 zones). With full coupling a table has ``n_zones ** n_legs`` entries: a table per leg
fits up to 4 pairs on 4 zones and 5 pairs on 3 zones; past that only a few shared tables fit, and
from 5 pairs on 4 zones no more than one."""

COUPLING_LABELS = ("full", "sparse", "custom")
"""How a variant's legs are coupled; ``"custom"`` is an adjacency matrix, given by the reads."""

FOOT_TEXT = {None: "airborne", "front": "on the ground, in front", "back": "on the ground, behind"}
FAULT_TEXT = {
    "stuck": "ignores its action and keeps its zone",
    "lifted": "is held in the first airborne zone and ignores its action",
}


@dataclass(frozen=True)
class Variant:
    """What an exported controller records of its hexapod variant."""

    n_pairs: int
    zones: str
    """The zone letters in index order (the cycle order of the discretization)."""
    feet: tuple[str | None, ...]
    """Per zone, ``None`` (airborne), ``"front"`` or ``"back"`` (on the ground)."""
    basis: str
    """The basis's name (``"cyclic"``, ``"goto"`` or a user's)."""
    next_zone: tuple[tuple[int, ...], ...]
    """``next_zone[z][k]``: the zone action ``k`` moves a leg in zone ``z`` to (what the actions
    mean, :attr:`actions`)."""
    coupling: str
    """One of :data:`COUPLING_LABELS`."""
    faults: dict[str, str]
    """Leg name -> ``"stuck"`` or ``"lifted"``: legs the variant's robot does not move."""

    @classmethod
    def of(cls, model: HexapodModel) -> Variant:
        config = model.config
        coupling = config.coupling if isinstance(config.coupling, str) else "custom"
        zones = model.discretization
        return cls(
            model.morphology.n_pairs,
            zones.names,
            zones.feet,
            model.behaviours.name,
            model.behaviours.next_zone,
            coupling,
            dict(config.faults),
        )

    @property
    def agents(self) -> tuple[str, ...]:
        """Agent order: ``L1..Ln, R1..Rn``."""
        return Morphology(self.n_pairs).names

    @property
    def n_zones(self) -> int:
        return len(self.zones)

    @property
    def actions(self) -> tuple[tuple[str, str], ...]:
        """Per action index, its name and what it does."""
        discretization = Discretization(self.zones, self.feet)
        if self.next_zone == bases.cyclic(discretization).next_zone:
            cycle = " -> ".join([*self.zones, self.zones[0]])
            return (
                ("stay", "keep the current zone"),
                ("advance", f"move on to the next zone of the cycle {cycle}"),
            )
        if self.next_zone == bases.goto(discretization).next_zone:
            return tuple((f"goto_{zone}", f"move straight to zone {zone}") for zone in self.zones)
        return tuple(
            (
                f"action_{k}",
                "move to "
                + ", ".join(
                    f"{z}->{self.zones[row[k]]}"
                    for z, row in zip(self.zones, self.next_zone, strict=True)
                ),
            )
            for k in range(len(self.next_zone[0]))
        )

    def to_dict(self) -> dict[str, Any]:
        return {
            "n_pairs": self.n_pairs,
            "zones": self.zones,
            "feet": list(self.feet),
            "basis": self.basis,
            "next_zone": [list(row) for row in self.next_zone],
            "actions": [name for name, _ in self.actions],
            "coupling": self.coupling,
            "faults": self.faults,
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> Variant:
        """Return the variant of :meth:`to_dict`; ValueError naming the first field that is
        wrong."""
        n_pairs = check.integer("variant.n_pairs", data["n_pairs"], 2, MAX_LEG_PAIRS)
        if not isinstance(data["zones"], str) or not isinstance(data["feet"], list):
            raise ValueError("variant: expected zones as a string of letters, feet as a list")
        zones = Discretization(data["zones"], tuple(data["feet"]))
        faults = check.keys("variant.faults", data["faults"], Morphology(n_pairs).names)
        for leg, fault in faults.items():
            check.choice(f"variant.faults[{leg!r}]", fault, FAULTS)
        basis = bases.Basis(data["basis"], data["next_zone"])
        if basis.n_zones != zones.n_zones:
            raise ValueError(
                f"variant.next_zone: a row per zone of {zones.names!r} expected, got "
                f"{basis.n_zones} rows"
            )
        coupling = check.choice("variant.coupling", data["coupling"], COUPLING_LABELS)
        variant = cls(
            n_pairs, zones.names, zones.feet, basis.name, basis.next_zone, coupling, faults
        )
        if data["actions"] != [name for name, _ in variant.actions]:
            raise ValueError(
                f"variant.actions: the {variant.basis} basis on zones {zones.names} has actions "
                f"{[name for name, _ in variant.actions]}, got {data['actions']!r}"
            )
        return variant


@dataclass(frozen=True)
class LegLookup:
    """How one leg finds its action: ``table[sum_k zones[reads[k]] * radix[k]]``."""

    agent: str
    table: str
    """The key of the table it looks up (legs sharing a table name the same key)."""
    reads: tuple[int, ...]
    """The agent indices of the legs it reads, in its egocentric order (itself first)."""
    radix: tuple[int, ...]
    """The weight of each read zone: ``n_zones ** (K - 1 - k)``, itself most significant."""


@dataclass(frozen=True, eq=False)
class ExportedController:
    """A lookup-table controller as plain tables on one hexapod variant (see the module doc)."""

    variant: Variant
    tables: dict[str, np.ndarray]
    """Table key -> ``[n_zones ** K]`` uint8 actions, keys in order of first use by the legs."""
    legs: tuple[LegLookup, ...]
    """One per leg, in agent order."""
    source: str | None = None
    """Where the controller came from (a free text such as ``"controller.json on Kafka"``)."""

    @classmethod
    def of(
        cls, controller: LookupTableController, model: HexapodModel, source: str | None = None
    ) -> ExportedController:
        """Return the tables of ``controller`` on ``model``'s variant; ValueError when the
        controller is not one for this variant, or when its tables exceed
        :data:`MAX_EXPORT_ENTRIES`."""
        controller.check_model(model)
        entries = sum(table.size for table in controller.tables.values())
        if entries > MAX_EXPORT_ENTRIES:
            raise ValueError(
                f"controller: its tables hold {entries} entries in all, more than the "
                f"{MAX_EXPORT_ENTRIES} (MAX_EXPORT_ENTRIES, 2**20) an export writes; couple the "
                "legs sparsely or share tables to keep them small"
            )
        groups = controller.layout.groups
        names = model.morphology.names
        legs = tuple(
            LegLookup(
                agent,
                groups[agent],
                tuple(reads.tolist()),
                tuple(model.obs_weights[i, reads].tolist()),
            )
            for i, (agent, reads) in enumerate(zip(names, model.neighbours, strict=True))
        )
        tables = {key: controller.tables[key].astype(np.uint8) for key in controller.layout.tables}
        return cls(Variant.of(model), tables, legs, source)

    def legs_of(self, key: str) -> list[str]:
        """Return the legs that look up table ``key``."""
        return [leg.agent for leg in self.legs if leg.table == key]

    @cached_property
    def _lookup(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The tables concatenated, each leg's offset into them, and ``[n_legs, n_legs]``
        weights: leg ``i``'s entry is ``offsets[i] + zones @ weights[i]``."""
        keys = list(self.tables)
        starts = np.cumsum([0] + [self.tables[key].size for key in keys])
        n_legs = len(self.legs)
        weights = np.zeros((n_legs, n_legs), dtype=np.int64)
        for i, leg in enumerate(self.legs):
            weights[i, list(leg.reads)] = leg.radix
        offsets = np.array([starts[keys.index(leg.table)] for leg in self.legs])
        return np.concatenate([self.tables[key] for key in keys]), offsets, weights

    def step(self, zones: np.ndarray) -> np.ndarray:
        """Return ``[..., n_legs]`` joint zones -> ``[..., n_legs]`` basis behaviours, by the tables
        alone (what the exported C's ``hexapod_step`` computes)."""
        n_legs = len(self.legs)
        zones = np.asarray(zones)
        if not check.is_index_array(zones, self.variant.n_zones, (*zones.shape[:-1], n_legs)):
            raise ValueError(
                f"zones: expected integer arrays [..., {n_legs}] of zone indices in "
                f"[0, {self.variant.n_zones}), got {zones.dtype} array of shape {zones.shape}"
            )
        flat, offsets, weights = self._lookup
        return flat[offsets + zones.astype(np.int64) @ weights.T]

    # -- the JSON file ---------------------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        return {
            "format": FORMAT,
            "version": FORMAT_VERSION,
            "source": self.source,
            "lookup": "actions[i] = tables[legs[i].table][sum over k of "
            "zones[legs[i].reads[k]] * legs[i].radix[k]], zones and legs in agent order",
            "variant": self.variant.to_dict(),
            "agents": list(self.variant.agents),
            "tables": {key: table.tolist() for key, table in self.tables.items()},
            "legs": [
                {
                    "agent": leg.agent,
                    "table": leg.table,
                    "reads": list(leg.reads),
                    "radix": list(leg.radix),
                }
                for leg in self.legs
            ],
        }

    @classmethod
    def from_dict(cls, data: Any, path: str | Path = "data") -> ExportedController:
        """Return the controller of :meth:`to_dict`; ValueError naming ``path`` and what is
        wrong."""
        check.file_format(path, data, FORMAT, FORMAT_VERSION, "an exported controller")
        with naming_the_file(path):
            return cls._parse(data)

    @classmethod
    def _parse(cls, data: dict[str, Any]) -> ExportedController:
        variant = Variant.from_dict(data["variant"])
        agents = variant.agents
        if data["agents"] != list(agents):
            raise ValueError(f"agents: expected {list(agents)}, got {data['agents']!r}")
        n_actions = len(variant.actions)
        tables = {}
        for key, entries in data["tables"].items():  # the JSON lists, so that booleans are refused
            shape = (np.size(entries),)
            tables[key] = check.index_array(f"tables[{key!r}]", entries, shape, n_actions)
        if len(data["legs"]) != len(agents):
            raise ValueError(f"legs: expected {len(agents)} legs, got {len(data['legs'])}")
        legs = []
        for i, (agent, leg) in enumerate(zip(agents, data["legs"], strict=True)):
            shape = (np.size(leg["reads"]),)
            reads = check.index_array(f"legs[{i}].reads", leg["reads"], shape, len(agents))
            k = len(reads)
            radix = variant.n_zones ** np.arange(k - 1, -1, -1)
            if leg["agent"] != agent or k == 0 or reads[0] != i or len(set(reads)) != k:
                raise ValueError(
                    f"legs[{i}]: expected agent {agent!r} reading distinct legs, itself first; "
                    f"got {leg['agent']!r} reading {reads.tolist()}"
                )
            if leg["radix"] != radix.tolist():
                raise ValueError(f"legs[{i}].radix: expected {radix.tolist()}, got {leg['radix']}")
            if tables.get(leg["table"], np.empty(0)).size != variant.n_zones**k:
                raise ValueError(
                    f"legs[{i}].table: expected a table of {variant.n_zones**k} entries, got "
                    f"{leg['table']!r}"
                )
            legs.append(
                LegLookup(agent, leg["table"], tuple(reads.tolist()), tuple(radix.tolist()))
            )
        unused = sorted(set(tables) - {leg.table for leg in legs})
        if unused:
            raise ValueError(f"tables: {unused} are looked up by no leg")
        if data["source"] is not None and not isinstance(data["source"], str):
            raise ValueError(f"source: expected a string or null, got {data['source']!r}")
        tables = {key: table.astype(np.uint8) for key, table in tables.items()}
        return cls(variant, tables, tuple(legs), data["source"])

    @classmethod
    def load(cls, path: str | Path) -> ExportedController:
        """Read a file written by :func:`export_json`."""
        return cls.from_dict(read_json(path, "an exported controller"), path)


def json_text(value: Any, indent: str = "") -> str:
    """Return ``value`` as JSON, an object's keys and a list of objects one a line, and a list of
    numbers on one line (so that a table is one line, not one line an entry)."""
    inner = indent + " "
    if isinstance(value, dict) and value:
        items = [f"{inner}{json.dumps(k)}: {json_text(v, inner)}" for k, v in value.items()]
        return "{\n" + ",\n".join(items) + f"\n{indent}}}"
    if isinstance(value, list) and any(isinstance(v, (dict, list)) for v in value):
        return "[\n" + ",\n".join(inner + json_text(v, inner) for v in value) + f"\n{indent}]"
    return json.dumps(value, separators=(",", ":") if isinstance(value, list) else None)


def export_json(
    controller: LookupTableController,
    model: HexapodModel,
    out: str | Path,
    source: str | None = None,
) -> list[Path]:
    """Write ``controller``'s tables on ``model``'s variant to ``out/`` :data:`JSON_FILE`
    (atomically); returns ``[the path written]`` (a list, as :func:`agents.c_export.export_c`).
    ``source`` (free text) says where the controller came from. ValueError as
    :meth:`ExportedController.of`."""
    text = (json_text(ExportedController.of(controller, model, source).to_dict()) + "\n").encode()
    return [write_atomically(Path(out) / JSON_FILE, lambda file: file.write(text))]
