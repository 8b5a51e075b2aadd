"""Text views of a deterministic joint policy on a hexapod: its limit cycle and its attractors.

A policy is ``[S]`` joint actions (the DP optimum's, or a controller's
:meth:`~agents.controller.LookupTableController.joint_policy`), so the optimum and a learned
controller are shown the same way, by the analysis of :mod:`hexapod_envs.analysis`.
"""

from __future__ import annotations

import numpy as np

from hexapod_envs import analysis
from hexapod_envs.model import HexapodModel


def entered_cycle(
    model: HexapodModel, policy: np.ndarray, start: str
) -> tuple[np.ndarray, np.ndarray, int]:
    """Return ``(path, cycle, transient)`` of ``policy`` from the zones ``start``: the joint states
    it visits (:func:`~hexapod_envs.analysis.trajectory`), the limit cycle it runs into, and the
    steps before it enters that cycle."""
    s0 = int(model.encode_state(model.parse_init(start)))
    successors = analysis.successors(model, policy)
    cycle = analysis.cycle_from(successors, s0)
    path = analysis.trajectory(successors, s0, model.n_states)
    return path, cycle, int(np.argmax(np.isin(path, cycle)))


def cycle_summary(
    model: HexapodModel,
    policy: np.ndarray,
    start: str,
    entered: tuple[np.ndarray, np.ndarray, int] | None = None,
) -> str:
    """Return one line on the limit cycle ``policy`` runs into from ``start`` (``entered``: its
    :func:`entered_cycle`, where the caller has it already)."""
    _, cycle, transient = entered or entered_cycle(model, policy, start)
    gait = analysis.classify_cycle(model, cycle)
    kind = "a tripod" if gait.is_tripod else "not a tripod"
    states = " -> ".join(model.discretization.format(z) for z in gait.zones)
    return (
        f"limit cycle from {start} (entered after {transient} steps): period {gait.period}, "
        f"{kind}, {gait.speed:.3g} clicks/step, {gait.falls} fall(s) per cycle: {states}"
    )


def attractor_summary(model: HexapodModel, policy: np.ndarray) -> str:
    """How the policy's limit cycles share the joint states, and how many reach the tripod."""
    successors = analysis.successors(model, policy)
    cycle_id, cycles = analysis.limit_cycles(successors)
    sizes = np.bincount(cycle_id, minlength=len(cycles))
    lines = [f"{len(cycles)} limit cycle(s) over the {model.n_states} joint states"]
    for c in np.argsort(-sizes, kind="stable")[:5]:
        gait = analysis.classify_cycle(model, cycles[c])
        kind = "tripod" if gait.is_tripod else f"period {gait.period}"
        lines.append(
            f"  {sizes[c] / model.n_states:7.2%} of starts -> {kind}, {gait.speed:.3g} clicks/step"
        )
    try:
        tripod = analysis.tripod_cycle(model)
    except ValueError:
        return "\n".join(lines)
    reach = float(analysis.reach_fraction(successors, tripod))
    lines.append(f"reach the tripod from {reach:.2%} of the joint states")
    return "\n".join(lines)
