"""The tripods of the physics experiment, walked on the kinematic model and on the MuJoCo body: the
DP optimum's tripod (Kafka, from BCBCBC) and φ_tripod (Figure 3's controller, Cruse, from Figure
3's random initial condition): their speed, falls, return, the step from which they walk the
tripod cycle, and their gait diagrams as each place measures the zones."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from benchmarks.reproduce import body, figure3
from benchmarks.reproduce.kafka import HORIZON, START
from benchmarks.reproduce.physics import BODY, MODEL, PHI_TRIPOD, TRIPOD, dp_tripod
from hexapod_envs import cruse_v0


def walks(figure3_data: dict, steps: int, out: Path) -> list[dict[str, Any]]:
    """Return the DP tripod and φ_tripod, each walked ``steps`` steps on the model and on the body:
    their numbers and gait diagrams under ``"model"`` and ``"body"``, and the model they walk
    (``"robot"``)."""
    from agents.controller import LookupTableController
    from hexapod_envs.analysis import optimal_gain

    kafka, optimum = dp_tripod()
    cruse_env = cruse_v0.parallel_env()
    phi = LookupTableController.load(out / figure3.FILES["controller"], cruse_env)
    return [
        _walk(TRIPOD, kafka, optimum.policy, START, steps, optimum.gain_from()),
        _walk(
            PHI_TRIPOD,
            cruse_env.model,
            phi.joint_policy(cruse_env.model),
            figure3_data["initial_condition"],
            steps,
            optimal_gain(cruse_env.model),
        ),
    ]


def _walk(
    name: str, model, policy: np.ndarray, start: str, steps: int, gain: float
) -> dict[str, Any]:
    """One joint policy walked on the model and on the body from ``start``: per place, its speed,
    falls, greedy return (the first :data:`HORIZON` steps, over the best from ``start``), the step
    from which it walks the tripod cycle (None: not at the end) and its first
    :data:`figure3.GAIT_STEPS` steps as a gait diagram; ``gain`` (the model's optimal gain, from
    its ``init``) as ``optimal_gain``."""
    from hexapod_envs.analysis import best_return, tripod_cycle
    from hexapod_envs.rendering import gait_diagram

    policies, cycle = policy[None], tripod_cycle(model)
    best = best_return(model, start, HORIZON)
    out: dict[str, Any] = {"name": name, "start": start, "steps": steps, "robot": model}
    out["optimal_gain"] = gain
    columns = slice(0, figure3.GAIT_STEPS + 1)
    for where, walked in (
        (MODEL, body.model_walk(model, policies, steps, start)),
        (BODY, body.walk_policies(model, policies, steps, init=start)),
    ):
        fallen = np.r_[False, walked.fallen[:, 0]]
        out[where] = {
            "speed": float(walked.clicks.mean()),
            "falls": int(walked.fallen.sum()),
            "return": float(walked.reward[:HORIZON].sum()),
            "return_ratio": float(walked.reward[:HORIZON].sum() / best),
            "tripod_from": settled(walked.states[:, 0], cycle),
            "gait": gait_diagram(
                model.discretization,
                model.morphology.names,
                model.decode_state(walked.states[columns, 0]),
                odometer=float(walked.clicks[: figure3.GAIT_STEPS].sum()),
                fallen=fallen[columns],
            ),
        }
    return out


def settled(states: np.ndarray, cycle: np.ndarray) -> int | None:
    """Return the first step from which ``states`` stay on ``cycle`` to the end (None: not at the
    end)."""
    on = np.isin(states, cycle)
    if not on[-1]:
        return None
    off = np.flatnonzero(~on)
    return int(off[-1] + 1) if off.size else 0
