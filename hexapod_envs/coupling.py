"""Which legs each leg observes, in egocentric order (the paper's Figure 1).

Egocentric order: self, contralateral partner, ipsilateral others front to rear, contralateral
others front to rear, then filtered by the coupling graph. Mirroring the robot left-right maps each
leg's observation to its partner's, unchanged, so that mirrored legs can share one lookup table.
"""

from __future__ import annotations

import numpy as np

from hexapod_envs.morphology import Morphology

COUPLINGS = ("sparse", "full")


def adjacency(morphology: Morphology, coupling: str | np.ndarray) -> np.ndarray:
    """Return ``[n_legs, n_legs]`` bool, ``adj[i, j]`` = leg ``i`` observes leg ``j``.

    ``"sparse"`` (Cruse): self, the contralateral partner and the ipsilateral neighbours.
    ``"full"``: every leg. An explicit matrix must be square over the legs with a true diagonal.
    """
    n = morphology.n_legs
    if isinstance(coupling, str):
        if coupling == "full":
            return np.ones((n, n), dtype=bool)
        if coupling == "sparse":
            same_side = morphology.side[:, None] == morphology.side[None, :]
            gap = np.abs(morphology.rank[:, None] - morphology.rank[None, :])
            return (same_side & (gap <= 1)) | (~same_side & (gap == 0))
        raise ValueError(
            f"coupling: expected 'sparse', 'full' or an adjacency matrix, got {coupling!r}"
        )
    adj = np.asarray(coupling)
    if adj.shape != (n, n) or adj.dtype != bool:
        raise ValueError(
            f"coupling: an adjacency matrix must be a bool array of shape ({n}, {n}), "
            f"got dtype {adj.dtype} and shape {adj.shape}"
        )
    if not adj.diagonal().all():
        raise ValueError("coupling: every leg must observe itself (the diagonal must be all True)")
    return adj.copy()


def egocentric_neighbours(morphology: Morphology, adj: np.ndarray) -> list[np.ndarray]:
    """Per leg, the indices of the legs it observes, in egocentric order (self first)."""
    result = []
    for i in range(morphology.n_legs):
        partner = int(morphology.mirror[i])
        same = [j for j in range(morphology.n_legs) if morphology.side[j] == morphology.side[i]]
        other = [j for j in range(morphology.n_legs) if morphology.side[j] != morphology.side[i]]
        order = [i, partner] + [j for j in same if j != i] + [j for j in other if j != partner]
        result.append(np.array([j for j in order if adj[i, j]], dtype=np.int64))
    return result
