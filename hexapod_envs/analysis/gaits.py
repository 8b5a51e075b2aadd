"""Gait classification of a limit cycle: period, duty factors, phases, tripod, speed."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hexapod_envs.analysis.optimal import solve_average_reward
from hexapod_envs.model import HexapodModel
from hexapod_envs.validation import is_index_array

TRIPOD_SEQUENCES = {
    "ABC": ("BCCA", "CABC"),
    "ABDC": ("ABDDCC", "DCCABD"),
}
"""Per built-in discretization, the zone sequences of the two alternating tripods: the one of
``L1`` (``{L1, R2, L3}``) and the one of ``R1`` (``{R1, L2, R3}``), half a period apart."""


@dataclass(frozen=True)
class GaitReport:
    """What a cycle of joint states is as a gait.

    Attributes:
        zones: ``[period, n_legs]`` the cycle's joint zones.
        period: steps per cycle.
        duty_factor: ``[n_legs]`` the fraction of the cycle's steps each leg is in stance.
        phase_offset: ``[n_legs]`` when each leg's (first) stance begins, relative to ``L1``, as a
            fraction of the period in ``[0, 1)``; NaN for a leg (or all, if ``L1``) that never
            starts a stance (always or never on the ground).
        is_tripod: the two alternating leg groups (``{L1, R2, L3}``, ``{R1, L2, R3}`` on the
            hexapod) each move as one leg, half a period apart, and the cycle never falls.
        speed: distance walked, clicks per step.
        falls: steps of the cycle that fall.
        reward_per_step: the average reward, fall penalty included.
    """

    zones: np.ndarray
    period: int
    duty_factor: np.ndarray
    phase_offset: np.ndarray
    is_tripod: bool
    speed: float
    falls: int
    reward_per_step: float


def classify_cycle(model: HexapodModel, cycle_states) -> GaitReport:
    """Classify an ordered cycle of joint states (e.g. one of :func:`limit_cycles`).

    The step from the last state back to the first closes the cycle. Speed and falls come from
    :meth:`HexapodModel.step` on the joint actions that realise each step.
    """
    states = np.asarray(cycle_states)
    if states.ndim != 1 or states.size == 0 or not is_index_array(states, model.n_states):
        raise ValueError(
            f"cycle_states: expected a non-empty sequence of joint states in "
            f"[0, {model.n_states}), got {cycle_states!r}"
        )
    zones = model.decode_state(states)
    period = len(states)
    actions = model.basis_actions(zones, np.roll(zones, -1, axis=0), option="cycle_states")
    _, strokes, fallen = model.step(zones, actions)
    clicks = model.clicks(strokes)
    stance = model.ground[zones] & model.ground[np.roll(zones, -1, axis=0)]  # [T, L]
    onsets = stance & ~np.roll(stance, 1, axis=0)
    onset = np.where(onsets.any(axis=0), onsets.argmax(axis=0), np.nan)
    phase = ((onset - onset[0]) % period) / period

    groups = model.morphology.alternating_groups
    lead = zones[:, np.argmax(groups == 0)]
    expected = np.where(groups == 0, lead[:, None], np.roll(lead, -(period // 2))[:, None])
    is_tripod = bool(
        period % 2 == 0
        and not fallen.any()
        and np.unique(lead).size > 1
        and np.array_equal(zones, np.broadcast_to(expected, zones.shape))
    )
    falls = int(fallen.sum())
    return GaitReport(
        zones=zones,
        period=period,
        duty_factor=stance.mean(axis=0),
        phase_offset=phase,
        is_tripod=is_tripod,
        speed=float(clicks.mean()),
        falls=falls,
        reward_per_step=float(clicks.mean() - model.fall_clicks * falls / period),
    )


def tripod_cycle(model: HexapodModel) -> np.ndarray:
    """Return the ordered joint states of the tripod gait, from ``L1``'s first zone.

    3 zones: ``BCBCBC -> CACACA -> CBCBCB -> ACACAC``; 4 zones: ``{L1, R2, L3}`` cycle ``ABDDCC``
    while ``{R1, L2, R3}`` cycle ``DCCABD`` (6 states). Defined for the built-in discretizations.
    """
    names = model.discretization.names
    if names not in TRIPOD_SEQUENCES:
        raise ValueError(
            f"zones: the tripod is defined for the built-in discretizations "
            f"({', '.join(TRIPOD_SEQUENCES)}), not {names!r}"
        )
    sequences = np.array(
        [[names.index(c) for c in seq] for seq in TRIPOD_SEQUENCES[names]]
    )  # [2, T]
    zones = sequences[model.morphology.alternating_groups].T  # [T, L]
    return model.encode_state(zones)


def tripod_policy(model: HexapodModel) -> np.ndarray:
    """Return ``[n_states]`` the joint policy that steps through :func:`tripod_cycle` on its states
    and is the kinematic optimum's policy elsewhere (``ABDDCC`` with 4 zones)."""
    cycle = tripod_cycle(model)
    zones = model.decode_state(cycle)
    policy = solve_average_reward(model).policy.copy()
    policy[cycle] = model.encode_action(model.basis_actions(zones, np.roll(zones, -1, axis=0)))
    return policy
