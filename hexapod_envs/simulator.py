"""N robots on N treadmills, stepped in place: the state every environment API adapts.

The dynamics are :meth:`HexapodModel.step`; this module adds what is not a function of (zones, action):
the action noise ``p_fail``, the treadmill slip ``slip_std``, the odometers and the reward. All
randomness comes from the generator passed in, drawn in a fixed order (failures, then slip), so that
an environment of one robot and a batch of one give identical trajectories for the same seed.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hexapod_envs.model import HexapodModel


@dataclass
class StepOutcome:
    """What one step of a batch returns, each an array over the robots."""

    reward: np.ndarray  # [N] float64 clicks, fall penalty included
    clicks: np.ndarray  # [N] float64 distance walked this step, in clicks
    fallen: np.ndarray  # [N] bool


class RobotBatch:
    """The joint zones and odometers of ``n`` robots sharing one model."""

    def __init__(self, model: HexapodModel, n: int) -> None:
        self.model = model
        self.n = n
        self.zones = np.zeros((n, model.n_legs), dtype=np.int64)
        self.odometer = np.zeros(n)
        self.steps = np.zeros(n, dtype=np.int64)

    def reset(self, rng: np.random.Generator, init=None, mask: np.ndarray | None = None) -> None:
        """Reset the robots in ``mask`` (all by default) to ``init`` (the model's by default).

        ``init`` is anything :meth:`HexapodModel.parse_init` takes; ``"random"`` draws each leg's
        zone uniformly, so that joint states are uniform.
        """
        start = self.model.init if init is None else self.model.parse_init(init)
        idx = np.arange(self.n) if mask is None else np.flatnonzero(mask)
        if start is None:
            drawn = rng.integers(0, self.model.n_zones, size=(idx.size, self.model.n_legs))
            self.zones[idx] = self.model.hold_lifted(drawn)
        else:
            self.zones[idx] = start
        self.odometer[idx] = 0.0
        self.steps[idx] = 0

    def step(self, actions: np.ndarray, rng: np.random.Generator) -> StepOutcome:
        """Step every robot with ``actions [n, n_legs]``; the state is updated in place."""
        model, config = self.model, self.model.config
        model.check_actions(actions)
        fail = None
        if config.p_fail > 0:
            fail = rng.random(self.zones.shape) < config.p_fail
        self.zones, displacement, fallen = model.step(self.zones, actions, fail)
        if config.slip_std > 0:
            displacement = displacement * (1.0 + config.slip_std * rng.standard_normal(self.n))
        clicks = model.clicks(displacement)
        before = self.odometer
        self.odometer = before + clicks
        if config.odometer == "integer":
            reward = np.floor(self.odometer) - np.floor(before)
        else:
            reward = clicks.copy()
        reward -= model.fall_clicks * fallen
        self.steps += 1
        return StepOutcome(reward=reward, clicks=clicks, fallen=fallen)
