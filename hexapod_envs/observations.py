"""A leg's observation space and its observations for each ``obs_type`` ."""

from __future__ import annotations

import numpy as np
from gymnasium import spaces

from hexapod_envs.model import HexapodModel


def leg_observation_space(model: HexapodModel, leg: int, obs_type: str) -> spaces.Space:
    """``multidiscrete``: the observed zones; ``index``: one mixed-radix index, self most
    significant; ``onehot``: the observed zones one-hot, concatenated, float32."""
    k = int(model.obs_sizes[leg])
    if obs_type == "multidiscrete":
        return spaces.MultiDiscrete(np.full(k, model.n_zones, dtype=np.int64))
    if obs_type == "index":
        return spaces.Discrete(model.n_zones**k)
    return spaces.Box(0.0, 1.0, shape=(k * model.n_zones,), dtype=np.float32)


def observe(model: HexapodModel, zones: np.ndarray, leg: int, obs_type: str) -> np.ndarray:
    """Leg ``leg``'s observations for a batch of joint zones ``[N, n_legs]`` -> ``[N, ...]``."""
    if obs_type == "index":
        return zones @ model.obs_weights[leg]
    seen = model.observe_zones(zones, leg)
    if obs_type == "multidiscrete":
        return seen
    onehot = seen[..., None] == np.arange(model.n_zones)
    return onehot.reshape(*seen.shape[:-1], -1).astype(np.float32)
