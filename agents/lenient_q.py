"""Lenient Q-learning (Wei & Luke 2016, LMRL2's update) as a tabular rule.

A lenient learner forgives its partners' exploration early on: a temporal-difference error that
would lower ``Q(s, a)`` is ignored with probability ``leniency(s, a)``, high while ``(s, a)`` is
hot and falling as its temperature cools with every update of it. Late in learning every error
counts, so a stochastic reward is averaged rather than kept at its best (the optimists'
weakness in the partially stochastic climbing game).

The leniency draws: one uniform number per update, a counter-based function (a SplitMix64 hash)
of a key drawn once from the learner's generator and the update's cell and count. Each draw is
then a property of the run (its seed, the table cell and how often that cell was updated), not of
the order in which a batch of runs or of agents is updated, so :func:`agents.batched.learn_seeds`
draws exactly what the separate runs draw.
"""

from __future__ import annotations

import numpy as np

from agents.base import TabularLearner, TransitionBatch
from hexapod_envs import validation as check

KEYS = 2**53
"""Keys are drawn from ``[0, KEYS)`` (integers a float holds exactly, as saved scalars are)."""
_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_MIX = (np.uint64(0xBF58476D1CE4E5B9), np.uint64(0x94D049BB133111EB))


def _mix(x: np.ndarray) -> np.ndarray:
    """SplitMix64's finaliser of ``x + golden`` (uint64 arithmetic, modulo 2**64)."""
    x = x + _GOLDEN
    x = (x ^ (x >> np.uint64(30))) * _MIX[0]
    x = (x ^ (x >> np.uint64(27))) * _MIX[1]
    return x ^ (x >> np.uint64(31))


def counter_uniforms(*words: np.ndarray) -> np.ndarray:
    """Uniform doubles in ``[0, 1)``, one per element of the broadcast non-negative integer
    ``words`` (each hashed into the last): the same words give the same number."""
    state = np.zeros(np.broadcast_shapes(*(np.shape(w) for w in words)), np.uint64)
    for word in words:
        state = _mix(state ^ np.asarray(word).astype(np.uint64))
    return (state >> np.uint64(11)) * 2.0**-53


class LenientQ(TabularLearner):
    """Lenient Q-learning: the update of LMRL2 (Wei & Luke 2016, "Lenient learning in
    independent-learner stochastic cooperative games", JMLR 17)::

        delta = r + gamma * max_a' Q(s', a') - Q(s, a)
        Q(s, a) += alpha * delta   if delta > 0 or U > leniency(s, a),  U ~ uniform[0, 1)
        leniency(s, a) = 1 - exp(-lenience * T(s, a)),   T(s, a) = max_temperature * decay^n(s, a)

    ``n(s, a)`` is how often ``(s, a)`` was updated before (its temperature decays by ``decay``
    per update). LMRL2's defaults: ``alpha = 0.1``, ``max_temperature = 50``, ``decay = 0.995``
    (its temperature decay delta) and ``lenience = 1`` (its lenience moderation factor). Not
    taken from LMRL2: its Boltzmann action selection (exploration is the base class's
    epsilon-greedy) and its diffusion of temperature from the next state.

    Args:
        alpha: the learning rate, in ``(0, 1]``.
        max_temperature: the initial temperature of every ``(s, a)``, ``> 0``.
        decay: the temperature's factor per update, in ``(0, 1]``.
        lenience: the lenience moderation factor, ``> 0``.
        initial_value: the initial Q value.
        env, share, gamma, exploration, seed: see :class:`agents.base.TabularLearner`.
    """

    name = "lenient_q"
    hyperparameter_names = (
        "gamma",
        "alpha",
        "max_temperature",
        "decay",
        "lenience",
        "initial_value",
    )

    def __init__(
        self,
        env,
        *,
        alpha: float = 0.1,
        max_temperature: float = 50.0,
        decay: float = 0.995,
        lenience: float = 1.0,
        initial_value: float = 0.0,
        **kwargs,
    ) -> None:
        self.alpha = check.number("alpha", alpha, 0.0, 1.0, low_open=True)
        self.max_temperature = check.number("max_temperature", max_temperature, 0.0, low_open=True)
        self.decay = check.number("decay", decay, 0.0, 1.0, low_open=True)
        self.lenience = check.number("lenience", lenience, 0.0, low_open=True)
        self.initial_value = check.number("initial_value", initial_value)
        super().__init__(env, **kwargs)

    def initial_arrays(self) -> dict[str, np.ndarray]:
        """Return ``q`` (``initial_value``) and ``updates`` (how often each cell was updated: 0)."""
        return {
            "q": self.value_array(self.initial_value),
            "updates": np.zeros((self.layout.n_rows, self.layout.n_columns)),
        }

    def initial_scalars(self) -> dict[str, float]:
        """Return ``leniency_key``: the key of the leniency draws, drawn from the learner's
        generator."""
        return {"leniency_key": float(self.rng.integers(KEYS))}

    def leniency(self, updates: np.ndarray) -> np.ndarray:
        """Return the probability of ignoring a negative error in a cell updated ``updates``
        times."""
        temperature = self.max_temperature * self.decay**updates
        return 1.0 - np.exp(-self.lenience * temperature)

    def update_batch(self, arrays: dict[str, np.ndarray], batch: TransitionBatch) -> None:
        q, updates = arrays["q"], arrays["updates"].ravel()
        at = batch.cells(q)
        error = batch.rewards + self.bootstrap(q, batch) - q.ravel()[at]
        done = updates[at]
        # the cell within its own run's table: the same in a batch of runs as alone
        cell = batch.rows // batch.n_runs * q.shape[1] + batch.actions
        draw = counter_uniforms(arrays["leniency_key"][batch.runs], cell, done)
        taken = (error > 0) | (draw > self.leniency(done))
        q.ravel()[at] += np.where(taken, self.alpha * error, 0.0)
        updates[at] = done + 1.0
