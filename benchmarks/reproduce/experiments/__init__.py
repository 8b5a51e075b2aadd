"""The experiments of ``hexapod reproduce``, one module each (the contract:
:mod:`benchmarks.reproduce.experiment`), in the report's order.

:data:`EXPERIMENTS` lists them; the opt-in ones (``OPT_IN = True``) run only when named with
``hexapod reproduce --with ID``; ``hexapod reproduce --only ID`` runs just the ones named (and
those they need). :func:`select` picks a reproduction's experiments.
"""

from __future__ import annotations

from collections.abc import Sequence
from types import ModuleType

from benchmarks.reproduce.experiments import (
    baselines,
    body_seeds,
    continuous,
    damage,
    deep_baselines,
    figure3,
    figure5,
    noise,
    physics,
    search,
    seeds_at_optimum,
    sensitivity,
)

EXPERIMENTS: list[ModuleType] = [
    figure3,
    figure5,
    baselines,
    seeds_at_optimum,
    sensitivity,
    search,
    damage,
    noise,
    physics,
    body_seeds,
    continuous,
    deep_baselines,
]
"""Every experiment, in the order of the report's sections (and of results.json)."""


def select(
    chosen: Sequence[str] = (),
    experiments: Sequence[ModuleType] | None = None,
    only: Sequence[str] | None = None,
) -> list:
    """Return the experiments of a reproduction, in :data:`EXPERIMENTS` order (``experiments``:
    another list): every one not opt-in and the opt-in ones in ``chosen`` (ids); or, with ``only``
    (ids), just those and the experiments they need.

    Raises:
        ValueError: an id in ``chosen`` or ``only`` is no experiment's (the message lists the
            known ids), or an experiment needs one that does not run.
    """
    every = list(EXPERIMENTS if experiments is None else experiments)
    known = [module.ID for module in every]
    option, asked = ("--with", chosen) if only is None else ("--only", only)
    unknown = [name for name in asked if name not in known]
    if unknown:
        raise ValueError(
            f"{option}: unknown experiment {', '.join(map(repr, unknown))}; the experiments are "
            f"{', '.join(known)}"
        )
    if only is None:
        ids = {m.ID for m in every if not getattr(m, "OPT_IN", False) or m.ID in chosen}
    else:
        ids, needs = set(), {m.ID: getattr(m, "NEEDS", ()) for m in every}
        wanted = list(only)
        while wanted:
            name = wanted.pop()
            if name in known and name not in ids:
                ids.add(name)
                wanted.extend(needs[name])
    picked = [m for m in every if m.ID in ids]
    for module in picked:
        missing = [need for need in getattr(module, "NEEDS", ()) if need not in ids]
        if missing:
            raise ValueError(
                f"{option}: experiment {module.ID!r} needs {', '.join(map(repr, missing))}, which "
                f"does not run (add it to {option})"
            )
    return picked
