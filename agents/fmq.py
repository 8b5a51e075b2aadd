"""FMQ, the frequency maximum Q heuristic (Kapetanakis & Kudenko 2002), as a tabular rule.

Kapetanakis & Kudenko's independent learners of cooperative repeated games act on

    EV(s, a) = Q(s, a) + c * f(s, a) * r_max(s, a)

where ``r_max(s, a)`` is the best reward seen for ``(s, a)`` and ``f(s, a)`` the fraction of the
plays of ``(s, a)`` that paid it: an action that pays its best reward whenever the partner does its
part looks as good as that reward, however often a partner's exploration spoiled it (the
climbing game's relative overgeneralisation).
"""

from __future__ import annotations

import numpy as np

from agents.base import TabularLearner, TransitionBatch
from hexapod_envs import validation as check


class FMQ(TabularLearner):
    """Frequency maximum Q-learning (Kapetanakis & Kudenko 2002, "Reinforcement learning of
    coordination in cooperative multi-agent systems", AAAI)::

        r_max(s, a) <- max(r_max(s, a), r)        at_max: plays of (s, a) that paid r_max
        Q(s, a)     += alpha * (r + gamma * max_a' Q(s', a') - Q(s, a))
        greedy(s)    = argmax_a Q(s, a) + weight * at_max(s, a) / plays(s, a) * r_max(s, a)

    The paper's defaults: ``alpha = 0.9`` (its learning rate lambda) and ``weight = 10`` (its
    ``c``). Its games are one state, so ``r_max`` is over the immediate reward, as here; ``Q``
    bootstraps as Q-learning does on games of more states. The paper explores by Boltzmann
    selection over ``EV``; here exploration is the base class's epsilon-greedy around the greedy
    action above. An action never played counts ``EV = Q``.

    Args:
        alpha: the learning rate of ``Q``, in ``(0, 1]``.
        weight: the heuristic's weight ``c``, ``>= 0`` (0 is independent Q-learning).
        env, share, gamma, exploration, seed: see :class:`agents.base.TabularLearner`.
    """

    name = "fmq"
    hyperparameter_names = ("gamma", "alpha", "weight")

    def __init__(self, env, *, alpha: float = 0.9, weight: float = 10.0, **kwargs) -> None:
        self.alpha = check.number("alpha", alpha, 0.0, 1.0, low_open=True)
        self.weight = check.number("weight", weight, 0.0)
        super().__init__(env, **kwargs)

    def initial_arrays(self) -> dict[str, np.ndarray]:
        """Return ``q`` (0), ``r_max`` (``-inf``: none seen), ``plays`` and ``at_max`` (counts,
        0)."""
        counts = np.zeros((self.layout.n_rows, self.layout.n_columns))
        return {
            "q": self.value_array(0.0),
            "r_max": self.value_array(-np.inf),
            "plays": counts,
            "at_max": counts.copy(),
        }

    def greedy_actions(self, arrays: dict[str, np.ndarray], rows: np.ndarray) -> np.ndarray:
        """Return the first maximum of ``EV`` in each stacked row."""
        q, r_max, plays, at_max = (
            arrays[key].take(rows, axis=0) for key in ("q", "r_max", "plays", "at_max")
        )
        heuristic = at_max / np.maximum(plays, 1.0) * np.where(plays > 0, r_max, 0.0)
        return np.argmax(q + self.weight * heuristic, axis=-1)

    def update_batch(self, arrays: dict[str, np.ndarray], batch: TransitionBatch) -> None:
        q, r_max, plays, at_max = (arrays[key].ravel() for key in ("q", "r_max", "plays", "at_max"))
        at, reward = batch.cells(arrays["q"]), batch.rewards
        best = r_max[at]
        at_max[at] = np.where(reward > best, 1.0, at_max[at] + (reward == best))
        r_max[at] = np.maximum(best, reward)
        plays[at] += 1.0
        q[at] += self.alpha * (reward + self.bootstrap(arrays["q"], batch) - q[at])
