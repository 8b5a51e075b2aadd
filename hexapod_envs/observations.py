"""A leg's observation space and its observations for each ``obs_type``.

- ``multidiscrete``: the zones the leg observes, in egocentric order (self first).
- ``index``: the same as one mixed-radix index, self most significant.
- ``onehot``: the same zones one-hot, concatenated (float32).
- ``padded``: ``onehot`` padded with all-zero blocks to the widest leg's view, then the leg's role
  one-hot (``front``, ``centre``, ``rear``): every leg has the same space, as parameter-shared
  policies and SuperSuit's vector-env converters need, even with sparse coupling (where legs see
  3 or 4 legs), and the role tells one shared policy which leg it drives.
"""

from __future__ import annotations

import numpy as np
from gymnasium import spaces

from hexapod_envs.model import HexapodModel
from hexapod_envs.morphology import ROLES


def leg_observation_space(model: HexapodModel, leg: int, obs_type: str) -> spaces.Space:
    """Leg ``leg``'s observation space for ``obs_type`` (see the module docstring)."""
    k = int(model.obs_sizes[leg])
    if obs_type == "multidiscrete":
        return spaces.MultiDiscrete(np.full(k, model.n_zones, dtype=np.int64))
    if obs_type == "index":
        return spaces.Discrete(model.n_zones**k)
    if obs_type == "padded":
        k, roles = int(model.obs_sizes.max()), len(ROLES)
        return spaces.Box(0.0, 1.0, shape=(k * model.n_zones + roles,), dtype=np.float32)
    return spaces.Box(0.0, 1.0, shape=(k * model.n_zones,), dtype=np.float32)


def zones_onehot(seen: np.ndarray, n_zones: int) -> np.ndarray:
    """Return ``[..., K * n_zones]`` bool: observed zones ``seen [..., K]`` one-hot, each zone a
    block of ``n_zones``; a ``-1`` (padding) is an all-zero block."""
    return (seen[..., None] == np.arange(n_zones)).reshape(*seen.shape[:-1], -1)


def role_onehot(model: HexapodModel, leg: int) -> np.ndarray:
    """Return ``[len(ROLES)]`` bool: leg ``leg``'s role one-hot."""
    return np.array(ROLES) == model.morphology.roles[model.morphology.names[leg]]


class PaddedViews:
    """Every leg's egocentric view padded to the widest leg's, for all legs at once.

    Attributes:
        width: the most zones a leg observes, ``K_max``.
        valid: ``[n_legs, K_max]`` bool, which places of each leg's view hold a leg.
        neighbours: ``[n_legs, K_max]`` the leg each place reads (``HexapodModel.neighbours``,
            self first; 0 where not valid).
    """

    def __init__(self, model: HexapodModel) -> None:
        self.width = int(model.obs_sizes.max())
        self.valid = np.arange(self.width) < model.obs_sizes[:, None]
        self.neighbours = np.zeros((model.n_legs, self.width), dtype=np.int64)
        self.neighbours[self.valid] = np.concatenate(model.neighbours)

    def seen(self, zones: np.ndarray) -> np.ndarray:
        """Return ``[N, n_legs, K_max]`` the zones every leg of robots ``zones [N, n_legs]``
        observes, ``-1`` past the end of a leg's view."""
        return np.where(self.valid, zones[:, self.neighbours], -1)


def observe(model: HexapodModel, zones: np.ndarray, leg: int, obs_type: str) -> np.ndarray:
    """Leg ``leg``'s observations for a batch of joint zones ``[N, n_legs]`` -> ``[N, ...]``."""
    if obs_type == "index":
        return zones @ model.obs_weights[leg]
    seen = model.observe_zones(zones, leg)
    if obs_type == "multidiscrete":
        return seen
    if obs_type == "onehot":
        return zones_onehot(seen, model.n_zones).astype(np.float32)
    batch, missing = seen.shape[:-1], int(model.obs_sizes.max()) - seen.shape[-1]
    padding = np.zeros((*batch, missing * model.n_zones), bool)  # the zones a wider leg sees
    role = np.broadcast_to(role_onehot(model, leg), (*batch, len(ROLES)))
    return np.concatenate([zones_onehot(seen, model.n_zones), padding, role], -1).astype(np.float32)
