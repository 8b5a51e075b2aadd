"""How far the kinematic model's step agrees with the physics body's, measured, not assumed.

Over random (joint state, joint action) pairs: each robot is reset to the joint state, settles,
and takes the joint action for one decision step; the kinematic model's compiled tables say what
the same pair does there. Reported: how often the two agree on falling (against chance), the
correlation of their rewards, and how often the measured next joint state is the kinematic one.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hexapod_envs import validation as check
from hexapod_envs.model import HexapodModel
from hexapod_envs.physics.params import PhysicsParams
from hexapod_envs.physics.robots import PhysicsRobotBatch


@dataclass(frozen=True)
class Agreement:
    """The kinematic model against the physics body over ``pairs`` random (state, action) pairs.

    Attributes:
        pairs: pairs measured.
        fall_agreement: fraction of pairs on which both fall or neither does.
        kinematic_falls: fraction on which the kinematic model falls.
        physics_falls: fraction on which the body falls.
        missed_falls: fraction on which the kinematic model falls and the body does not.
        extra_falls: fraction on which the body falls and the kinematic model does not.
        reward_correlation: Pearson correlation of the two rewards (fall penalty included); None
            where it is undefined (:data:`UNDEFINED_CORRELATION`).
        clicks_correlation: the same of the clicks walked, over the pairs on which neither falls
            (None too where fewer than two such pairs, or the clicks of one side are constant).
        next_state_agreement: fraction on which the measured next joint state is the kinematic
            model's.
    """

    pairs: int
    fall_agreement: float
    kinematic_falls: float
    physics_falls: float
    missed_falls: float
    extra_falls: float
    reward_correlation: float | None
    clicks_correlation: float | None
    next_state_agreement: float

    @property
    def chance(self) -> float:
        """The fall agreement of independent falls at the same two rates: the figure
        ``fall_agreement`` is worth something only above it."""
        k, p = self.kinematic_falls, self.physics_falls
        return k * p + (1 - k) * (1 - p)


UNDEFINED_CORRELATION = (
    "a correlation is undefined (None) over fewer than two pairs, or where one side is constant "
    "(the same reward on every pair: no variance to correlate)"
)


def pearson(a: np.ndarray, b: np.ndarray) -> float | None:
    """Pearson's correlation of ``a`` and ``b``; None where it is undefined
    (:data:`UNDEFINED_CORRELATION`)."""
    if a.size < 2 or a.std() == 0 or b.std() == 0:
        return None
    return float(np.corrcoef(a, b)[0, 1])


def measure_agreement(
    model: HexapodModel,
    params: PhysicsParams | None = None,
    *,
    pairs: int = 1000,
    seed: int = 0,
    batch: int = 100,
    progress=None,
) -> Agreement:
    """Measure :class:`Agreement` over ``pairs`` uniform random (joint state, joint action) pairs
    of ``model`` (small enough to compile), drawn from ``seed``, stepping ``batch`` robots at a
    time. ``progress(done, total)``, if given, is called after each batch."""
    check.integer("pairs", pairs, 1)
    check.integer("batch", batch, 1)
    seed = check.seed("seed", seed)
    tables = model.tables
    rng = np.random.default_rng(seed)
    states = rng.integers(0, model.n_states, size=pairs)
    actions = rng.integers(0, model.n_joint_actions, size=pairs)
    robots = PhysicsRobotBatch(model, min(batch, pairs), params)
    reward = np.empty(pairs)
    clicks = np.empty(pairs)
    fallen = np.empty(pairs, dtype=bool)
    next_state = np.empty(pairs, dtype=np.int64)
    for start in range(0, pairs, robots.n):
        chunk = slice(start, min(start + robots.n, pairs))
        k = chunk.stop - chunk.start
        mask = np.arange(robots.n) < k
        robots.reset(rng, model.decode_state(states[chunk]), mask=mask)
        joint = np.zeros(robots.n, dtype=np.int64)
        joint[:k] = actions[chunk]
        outcome = robots.step_joint(joint, rng)
        reward[chunk] = outcome.reward[:k]
        clicks[chunk] = outcome.clicks[:k]
        fallen[chunk] = outcome.fallen[:k]
        next_state[chunk] = robots.state[:k]
        if progress is not None:
            progress(chunk.stop, pairs)
    kin_fallen = tables.fallen[states, actions]
    kin_clicks = tables.clicks[states, actions]
    kin_reward = kin_clicks - model.fall_clicks * kin_fallen
    standing = ~kin_fallen & ~fallen
    return Agreement(
        pairs=pairs,
        fall_agreement=float(np.mean(kin_fallen == fallen)),
        kinematic_falls=float(kin_fallen.mean()),
        physics_falls=float(fallen.mean()),
        missed_falls=float(np.mean(kin_fallen & ~fallen)),
        extra_falls=float(np.mean(~kin_fallen & fallen)),
        reward_correlation=pearson(kin_reward, reward),
        clicks_correlation=pearson(kin_clicks[standing], clicks[standing]),
        next_state_agreement=float(np.mean(tables.next_state[states, actions] == next_state)),
    )
