"""The mirror-symmetry bound: why the paper's GA reaches the tripod from 98.4%.

A joint state is mirror-symmetric when every left leg is in the same zone as its right partner.
Mirroring the robot maps each leg's egocentric observation to its partner's unchanged, so in a
symmetric state two mirrored legs that share one lookup table see the same thing and do the same
thing: the next state is symmetric again. The tripod is not symmetric (``L1`` and ``R1`` are always
half a period apart), so no symmetric start state can reach it.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from hexapod_envs.model import HexapodModel


def mirror_state(model: HexapodModel, states) -> np.ndarray:
    """Return the left-right mirror of joint states (``L_k`` and ``R_k`` swap zones), same shape."""
    return model.encode_state(model.decode_state(states)[..., model.morphology.mirror])


def mirror_action(model: HexapodModel, joint_actions) -> np.ndarray:
    """Return the left-right mirror of joint actions (``L_k`` and ``R_k`` swap actions), same
    shape."""
    return model.encode_action(model.decode_action(joint_actions)[..., model.morphology.mirror])


def symmetric_states(model: HexapodModel) -> np.ndarray:
    """Return the joint states that are their own mirror (``n_zones ** n_pairs`` of them)."""
    states = np.arange(model.n_states)
    return states[mirror_state(model, states) == states]


def symmetry_bound(model: HexapodModel) -> float:
    """Return the largest fraction of start states from which a controller with mirrored shared
    tables can reach a non-symmetric gait such as the tripod: ``1 - symmetric / S`` (Cruse:
    4032/4096)."""
    return 1.0 - symmetric_states(model).size / model.n_states


def mirrored_leg_tables(model: HexapodModel, pair_tables: Sequence[np.ndarray]) -> list[np.ndarray]:
    """Leg tables (agent order) in which ``L_k`` and ``R_k`` share ``pair_tables[k - 1]``."""
    n_pairs = model.morphology.n_pairs
    if len(pair_tables) != n_pairs:
        raise ValueError(
            f"pair_tables: expected {n_pairs} tables (one per pair), got {len(pair_tables)}"
        )
    mirror = model.morphology.mirror
    if not np.array_equal(model.adjacency[np.ix_(mirror, mirror)], model.adjacency):
        raise ValueError(
            "coupling: the coupling graph is not left-right symmetric, so mirrored legs do not "
            "observe mirrored legs and cannot share tables"
        )
    return [np.asarray(t) for t in pair_tables] * 2
