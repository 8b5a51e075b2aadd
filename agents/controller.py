"""A cellular-automaton controller: one lookup table per agent (or per shared group).

Each agent looks up its action in its table at its flat observation index: ``a = phi(s)``. This is
what every learner's ``greedy_controller()`` returns and what the GA evolves; the analysis of
``hexapod_envs`` studies it through :meth:`LookupTableController.leg_tables`.
"""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path

import numpy as np

from agents.layout import TableLayout

FORMAT = "hexapod-gaits/lookup-table-controller"
FORMAT_VERSION = 1


def write_atomically(path: str | Path, write) -> None:
    """Call ``write(file)`` on a temporary file beside ``path``, then move it into place."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as file:
            write(file)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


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
            table = np.asarray(table)
            if table.shape != (n_obs,) or not np.issubdtype(table.dtype, np.integer):
                raise ValueError(
                    f"tables[{key!r}]: expected {n_obs} integer actions, got {table.dtype} "
                    f"array of shape {table.shape}"
                )
            if table.size and (table.min() < 0 or table.max() >= n_act):
                raise ValueError(f"tables[{key!r}]: actions must lie in [0, {n_act})")
            checked[key] = table.astype(np.int64)
        self.layout = layout
        self.tables = checked

    def act(self, observations: dict) -> dict:
        """The action of every agent present in ``observations``."""
        layout = self.layout
        return {
            agent: layout.actions[agent].value(
                self.tables[layout.groups[agent]][layout.observations[agent].index(obs)]
            )
            for agent, obs in observations.items()
        }

    def leg_tables(self) -> list[np.ndarray]:
        """One table per agent, in agent order (the form the hexapod analysis takes)."""
        return [self.tables[self.layout.groups[a]] for a in self.layout.agents]

    def to_dict(self) -> dict:
        return {
            "format": FORMAT,
            "version": FORMAT_VERSION,
            "agents": list(self.layout.agents),
            "groups": self.layout.groups,
            "tables": {key: table.tolist() for key, table in self.tables.items()},
        }

    def save(self, path: str | Path) -> None:
        """Write the controller as JSON (atomically)."""
        text = json.dumps(self.to_dict(), indent=1).encode()
        write_atomically(path, lambda file: file.write(text))

    @classmethod
    def load(cls, path: str | Path, env) -> LookupTableController:
        """Read a controller saved by :meth:`save`, for ``env`` (whose spaces it must fit)."""
        data = json.loads(Path(path).read_text())
        if data.get("format") != FORMAT or data.get("version") != FORMAT_VERSION:
            raise ValueError(
                f"{path}: not a lookup-table controller of format version {FORMAT_VERSION} "
                f"(format {data.get('format')!r}, version {data.get('version')!r})"
            )
        layout = TableLayout.from_env(env, share=data["groups"])
        if list(layout.agents) != data["agents"]:
            raise ValueError(f"{path}: saved for agents {data['agents']}, env has {layout.agents}")
        return cls(layout, {k: np.array(v, dtype=np.int64) for k, v in data["tables"].items()})
