"""A cellular-automaton controller: one lookup table per agent (or per shared group).

Each agent looks up its action in its table at its flat observation index: ``a = phi(s)``. This is
what every learner's ``greedy_controller()`` returns and what the GA evolves. The controller works
on any PettingZoo env with discrete spaces; on a hexapod env its methods that take the env's
``HexapodModel`` are thin adapters over :mod:`hexapod_envs.analysis` (joint policy, successor map,
attractors, reach fraction, basin portrait) and :func:`hexapod_envs.rendering.policy_gait`. They
rely on the hexapod convention that a leg's flat observation index is
:meth:`HexapodModel.observe_index` (true of the ``multidiscrete`` and ``index`` observations).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from agents.layout import TableLayout
from hexapod_envs import analysis
from hexapod_envs import validation as check
from hexapod_envs.analysis import gaits
from hexapod_envs.analysis.portrait import basin_portrait
from hexapod_envs.files import naming_the_file, read_json, write_atomically
from hexapod_envs.model import HexapodModel
from hexapod_envs.rendering import policy_gait
from hexapod_envs.zones import FOOT_AIRBORNE, FOOT_FRONT

FORMAT = "hexapod-gaits/lookup-table-controller"
FORMAT_VERSION = 2
VERSIONS = (1, 2)
"""Versions :meth:`LookupTableController.load` reads: 1 recorded no variant (checked by its table
sizes only), 2 does."""


class LookupTableController:
    """Deterministic lookup-table controller over a :class:`TableLayout`.

    Args:
        layout: which table each agent reads and the sizes of its spaces.
        tables: table key -> int array ``[observation index] -> action index``.
    """

    def __init__(self, layout: TableLayout, tables: dict[str, np.ndarray]) -> None:
        if set(tables) != set(layout.tables):
            raise ValueError(f"tables: expected keys {sorted(layout.tables)}, got {sorted(tables)}")
        checked = {}
        for key, table in tables.items():
            n_obs, n_act = layout.table_shape(key)
            checked[key] = check.index_array(f"tables[{key!r}]", table, (n_obs,), n_act).copy()
        self.layout = layout
        self.tables = checked

    def act(self, observations: dict) -> dict:
        """Return the action of every agent present in ``observations``."""
        layout = self.layout
        return {
            agent: layout.actions[agent].value(
                self.tables[layout.groups[agent]][layout.observations[agent].index(obs)]
            )
            for agent, obs in observations.items()
        }

    def leg_tables(self) -> list[np.ndarray]:
        """Return one table per agent, in agent order (the form the hexapod analysis takes)."""
        return [self.tables[self.layout.groups[a]] for a in self.layout.agents]

    # -- the hexapod side: thin adapters over hexapod_envs.analysis --------------------------------
    def check_model(self, model: HexapodModel) -> None:
        """Raise unless this controller's agents and table sizes are those of ``model``'s legs."""
        names = model.morphology.names
        if self.layout.agents != names:
            raise ValueError(
                f"model: the controller is for agents {self.layout.agents}, not {names}"
            )
        sizes = model.n_zones**model.obs_sizes
        for agent, size in zip(names, sizes, strict=True):
            shape = self.layout.table_shape(self.layout.groups[agent])
            if shape != (size, model.n_actions):
                raise ValueError(
                    f"model: {agent}'s table is {shape[0]} observations x {shape[1]} actions, the "
                    f"model's leg needs {size} x {model.n_actions}"
                )

    def joint_policy(self, model: HexapodModel) -> np.ndarray:
        """Return ``[S]``: the joint action the controller takes in every joint state."""
        self.check_model(model)
        return analysis.joint_policy_from_tables(model, self.leg_tables())

    def successors(self, model: HexapodModel) -> np.ndarray:
        """Return ``[S]``: the next joint state of every joint state (the CA's functional graph)."""
        return analysis.successors(model, self.joint_policy(model))

    def attractors(self, model: HexapodModel) -> tuple[np.ndarray, list[np.ndarray]]:
        """Return the limit cycles and the cycle every start runs into
        (:func:`analysis.limit_cycles`)."""
        return analysis.limit_cycles(self.successors(model))

    def reach_fraction(self, model: HexapodModel, target="tripod") -> float:
        """Return the fraction of all joint states whose limit cycle is ``target`` (see
        :func:`target_cycle`): the GA's fitness of this controller."""
        return float(analysis.reach_fraction(self.successors(model), target_cycle(model, target)))

    def portrait(self, model: HexapodModel, path: str | Path, target="tripod", **kwargs) -> Path:
        """Draw the attractor basin portrait of ``target`` (the paper's Figure 3, right) as a PNG,
        its states labelled with their zone strings; ``kwargs`` as :func:`basin_portrait`."""
        kwargs.setdefault(
            "labels",
            lambda states: [model.discretization.format(z) for z in model.decode_state(states)],
        )
        return basin_portrait(self.successors(model), target_cycle(model, target), path, **kwargs)

    def gait_diagram(self, model: HexapodModel, init, steps: int) -> str:
        """Return the gait diagram (the paper's Figure 3, left) of ``steps`` steps from ``init`` (a
        zone string such as ``"ADBCAB"`` or ``[n_legs]`` zone indices), with its falls and odometer.
        """
        return policy_gait(model, self.joint_policy(model), init, steps)

    @classmethod
    def from_cycle(
        cls, env, cycle, default: int | dict[str, np.ndarray] = 0, share="roles"
    ) -> LookupTableController:
        """Return the controller that steps a hexapod env's robot through an ordered cycle of joint
        states.

        Args:
            env: a hexapod env (its ``model`` gives the dynamics and the observations).
            cycle: the cycle, as :func:`target_cycle` takes it.
            default: the action of every table entry the cycle does not visit: one action, or
                tables (key -> ``[n_observations]`` actions) to start from.
            share: as :meth:`TableLayout.from_env`.

        Raises ``ValueError`` when no basis behaviour makes a leg's step of the cycle, or when two
        visits of one table entry (two legs sharing it, or two times) need different actions.
        """
        model = hexapod_model(env)
        layout = TableLayout.from_env(env, share)
        if isinstance(default, dict):
            tables = {key: np.array(table, dtype=np.int64) for key, table in default.items()}
        else:
            tables = {key: np.full(layout.table_shape(key)[0], default) for key in layout.tables}
        cls(layout, tables).check_model(model)
        zones = model.decode_state(target_cycle(model, cycle))  # [T, L]
        actions = model.basis_actions(zones, np.roll(zones, -1, axis=0), option="cycle")
        observed = model.observe_index(zones)
        for key in layout.tables:
            legs = [j for j, agent in enumerate(layout.agents) if layout.groups[agent] == key]
            seen, wanted = observed[:, legs].ravel(), actions[:, legs].ravel()
            tables[key][seen] = wanted
            clash = tables[key][seen] != wanted
            if clash.any():
                t = np.argmax(clash) // len(legs)
                raise ValueError(
                    f"cycle: table {key!r} would need two actions for one observation (in "
                    f"{model.discretization.format(zones[t])})"
                )
        return cls(layout, tables)

    def to_dict(self) -> dict:
        """Return the controller as JSON-able data: its format, agents, sharing, tables and the
        variant of env it was made for (None for envs that do not describe one)."""
        return {
            "format": FORMAT,
            "version": FORMAT_VERSION,
            "agents": list(self.layout.agents),
            "groups": self.layout.groups,
            "variant": self.layout.variant,
            "tables": {key: table.tolist() for key, table in self.tables.items()},
        }

    def save(self, path: str | Path) -> None:
        """Write the controller as JSON (atomically)."""
        text = json.dumps(self.to_dict(), indent=1).encode()
        write_atomically(path, lambda file: file.write(text))

    @classmethod
    def read(cls, path: str | Path) -> dict:
        """Return the saved data of a controller file, checked as far as it can be without its env
        (its format and version, agent names, sharing, tables of integer actions); whatever is wrong
        is a ValueError naming the file."""
        data = read_json(path, "a controller file")
        version = data.get("version") if isinstance(data, dict) else None
        latest = version if version in VERSIONS else FORMAT_VERSION
        check.file_format(path, data, FORMAT, latest, "a controller file")
        with naming_the_file(path):
            return cls._checked(data)

    @classmethod
    def load(cls, path: str | Path, env) -> LookupTableController:
        """Read a controller saved by :meth:`save`, for ``env``: its agents, sharing and table
        sizes must fit the env's, and (for files that record one) the variant it was made for
        must be the env's. Whatever is wrong with the file is a ValueError naming it."""
        data = cls.read(path)
        with naming_the_file(path):
            return cls._for_env(data, env)

    @staticmethod
    def _checked(data: dict) -> dict:
        agents, groups, tables = data["agents"], data["groups"], data["tables"]
        if not isinstance(agents, list) or not all(isinstance(a, str) for a in agents):
            raise ValueError(f"agents: expected a list of agent names, got {agents!r:.80}")
        if not isinstance(groups, dict) or not all(isinstance(g, str) for g in groups.values()):
            raise ValueError(f"groups: expected agent -> table key, got {groups!r:.80}")
        if not isinstance(tables, dict):
            raise ValueError(f"tables: expected table key -> actions, got {tables!r:.80}")
        for key, table in tables.items():
            if not isinstance(table, list) or not all(type(action) is int for action in table):
                raise ValueError(
                    f"tables[{key!r}]: expected a list of integer actions, got {table!r:.80}"
                )
            if table and not 0 <= min(table) <= max(table) < 2**63:
                raise ValueError(
                    f"tables[{key!r}]: expected actions from 0, got values from {min(table)} to "
                    f"{max(table)}"
                )
        return data

    @classmethod
    def _for_env(cls, data: dict, env) -> LookupTableController:
        agents, groups, tables = data["agents"], data["groups"], data["tables"]
        layout = TableLayout.from_env(env, share=groups)
        if list(layout.agents) != agents:
            raise ValueError(f"saved for agents {agents}, the env has {list(layout.agents)}")
        saved = data.get("variant")
        if data["version"] >= 2 and saved != layout.variant:
            raise ValueError(
                f"made for the variant {_describe(saved)}, not for the env's "
                f"{_describe(layout.variant)}"
            )
        return cls(layout, {key: np.array(table, dtype=np.int64) for key, table in tables.items()})


def _describe(variant: dict | None) -> str:
    if variant is None:
        return "(none recorded)"
    return ", ".join(f"{key}={value!r}" for key, value in variant.items())


def hexapod_model(env, what: str = "env") -> HexapodModel:
    """Return the ``HexapodModel`` of a hexapod env; ``ValueError`` for any other env."""
    model = getattr(env, "model", None)
    if not isinstance(model, HexapodModel):
        raise ValueError(
            f"{what}: expected a hexapod env (with a HexapodModel as `model`), got "
            f"{type(env).__name__}"
        )
    return model


def target_cycle(model: HexapodModel, target="tripod") -> np.ndarray:
    """Return an ordered cycle of joint states: ``"tripod"`` (:func:`gaits.tripod_cycle`), zone
    strings in agent order (``["ADBABD", ...]``) or joint state indices."""
    if isinstance(target, str):
        if target != "tripod":
            raise ValueError(
                f"target: expected 'tripod', a list of zone strings or joint states, got {target!r}"
            )
        return np.asarray(gaits.tripod_cycle(model), dtype=np.int64)
    items = list(target)
    if items and all(isinstance(item, str) for item in items):
        return np.array(
            [
                model.encode_state(model.discretization.parse(z, model.n_legs, "target"))
                for z in items
            ]
        )
    states = np.asarray(items)
    if states.ndim != 1 or states.size == 0 or not np.issubdtype(states.dtype, np.integer):
        raise ValueError(
            f"target: expected 'tripod', a list of zone strings or joint states, got {target!r}"
        )
    if states.min() < 0 or states.max() >= model.n_states or np.unique(states).size != states.size:
        raise ValueError(
            f"target: expected distinct joint states in [0, {model.n_states}), got {target!r}"
        )
    return states.astype(np.int64)


def tripod_controller(env) -> LookupTableController:
    """Return a hand-designed tripod controller with mirrored legs sharing a table per role.

    It steps through :func:`gaits.tripod_cycle`; elsewhere a leg obeys a local rule in the spirit
    of Cruse's coordination rules: a leg in the air keeps swinging forward and touches down; a foot
    planted in front strokes back as soon as a leg it observes is in the air; a foot at the back
    lifts as soon as a leg it observes is on the ground. On the 4-zone Cruse robot that rule alone
    is the tripod on its cycle and reaches it from 3100 of the 4096 joint states; on the 3-zone
    robot the cycle's own entries override it.
    """
    model = hexapod_model(env)
    layout = TableLayout.from_env(env, "roles")
    rule = {}
    for key in layout.tables:
        agent = next(a for a in layout.agents if layout.groups[a] == key)
        leg = model.morphology.names.index(agent)
        k = int(model.obs_sizes[leg])
        seen = np.arange(model.n_zones**k)[:, None] // model.n_zones ** np.arange(k - 1, -1, -1)
        seen %= model.n_zones  # [n_obs, K] observed zones, self first
        foot = model.foot_code[seen]
        others_air = (foot[:, 1:] == FOOT_AIRBORNE).any(axis=1)
        others_ground = (foot[:, 1:] != FOOT_AIRBORNE).any(axis=1)
        advance = np.select(
            [foot[:, 0] == FOOT_AIRBORNE, foot[:, 0] == FOOT_FRONT],
            [True, others_air],
            others_ground,
        )
        after = np.where(advance, (seen[:, 0] + 1) % model.n_zones, seen[:, 0])
        rule[key] = model.basis_actions(seen[:, 0], after, leg, option="cycle")
    return LookupTableController.from_cycle(env, "tripod", default=rule)
