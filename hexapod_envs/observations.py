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


def observe(model: HexapodModel, zones: np.ndarray, leg: int, obs_type: str) -> np.ndarray:
    """Leg ``leg``'s observations for a batch of joint zones ``[N, n_legs]`` -> ``[N, ...]``."""
    if obs_type == "index":
        return zones @ model.obs_weights[leg]
    seen = model.observe_zones(zones, leg)
    if obs_type == "multidiscrete":
        return seen
    onehot = (seen[..., None] == np.arange(model.n_zones)).reshape(*seen.shape[:-1], -1)
    if obs_type == "padded":
        padding = (int(model.obs_sizes.max()) - seen.shape[-1]) * model.n_zones
        role = np.array(ROLES) == model.morphology.roles[model.morphology.names[leg]]
        blocks = (onehot, np.zeros((*seen.shape[:-1], padding), bool))
        onehot = np.concatenate(
            [*blocks, np.broadcast_to(role, (*seen.shape[:-1], len(ROLES)))], -1
        )
    return onehot.astype(np.float32)
