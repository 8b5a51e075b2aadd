"""Tabular Q-learners for cooperative multi-agent envs: each writes only its update rule.

Every agent learns over its own observation and its own action (the others are part of its
environment); agents sharing a table learn it together (see :mod:`agents.base` for the semantics
common to all of them: bootstrap, tie-breaking, update order).

- :class:`CooperativeQ`: the paper's cooperative Q-learning (Barfoot, Earon & D'Eleuterio),
  optimistic in the reward through the memory ``r_max``.
- :class:`IndependentQ`: standard Q-learning with a learning rate, each agent on its own.
- :class:`DistributedQ`: Lauer & Riedmiller (2000), optimistic in the value, with a policy table
  changed only on strict improvement (which coordinates agents among equally good optima).
- :class:`HystereticQ`: Matignon, Laurent & Le Fort-Piat (2007), a fast learning rate for good news
  and a slow one for bad news.

The default discount is ``gamma = 0.9``: the paper leaves it open (``gamma in [0, 1)``); 0.9 gives a
horizon of about 10 steps, the length of the paper's episodes.
"""

from __future__ import annotations

import numpy as np

from agents.base import TabularLearner, TransitionBatch, row_max
from hexapod_envs import validation as check


class CooperativeQ(TabularLearner):
    """Learn by the paper's cooperative Q-learning::

        r_max(s, a) <- max(r_max(s, a), r)
        Q(s, a)     <- r_max(s, a) + gamma * max_a' Q(s', a')

    ``r_max`` starts at ``-inf`` so the first reward observed for ``(s, a)`` is taken; ``Q`` starts
    at ``initial_value``. There is no learning rate: ``Q`` is overwritten with the best reward seen
    and the value of the latest next state.

    Args:
        initial_value: the initial Q value (the paper does not say; 0 by default).
        env, share, gamma, exploration, seed: see :class:`agents.base.TabularLearner`.

    Raises:
        ValueError: a bad hyperparameter, named.
    """

    name = "cooperative_q"
    hyperparameter_names = ("gamma", "initial_value")

    def __init__(self, env, *, initial_value: float = 0.0, **kwargs) -> None:
        self.initial_value = check.number("initial_value", initial_value, -np.inf, np.inf)
        super().__init__(env, **kwargs)

    def initial_arrays(self) -> dict[str, np.ndarray]:
        """Return ``q`` filled with ``initial_value`` and ``r_max`` with ``-inf``."""
        return {"q": self.value_array(self.initial_value), "r_max": self.value_array(-np.inf)}

    def update_batch(self, arrays: dict[str, np.ndarray], batch: TransitionBatch) -> None:
        """Raise each cell's ``r_max`` to its reward and overwrite its ``Q`` with ``r_max`` plus
        the discounted next value, in place."""
        q, r_max = arrays["q"], arrays["r_max"]
        at = batch.cells(q)
        best = np.maximum(r_max.ravel()[at], batch.rewards)
        r_max.ravel()[at] = best
        q.ravel()[at] = best + self.bootstrap(q, batch)


class IndependentQ(TabularLearner):
    """Learn by independent Q-learning: ``Q(s, a) += alpha * (r + gamma * max_a' Q(s', a') -
    Q(s, a))``.

    Args:
        alpha: the learning rate, in ``(0, 1]``.
        initial_value: the initial Q value.
        env, share, gamma, exploration, seed: see :class:`agents.base.TabularLearner`.

    Raises:
        ValueError: a bad hyperparameter, named.
    """

    name = "independent_q"
    hyperparameter_names = ("gamma", "alpha", "initial_value")

    def __init__(self, env, *, alpha: float = 0.1, initial_value: float = 0.0, **kwargs) -> None:
        self.alpha = check.number("alpha", alpha, 0.0, 1.0, low_open=True)
        self.initial_value = check.number("initial_value", initial_value, -np.inf, np.inf)
        super().__init__(env, **kwargs)

    def initial_arrays(self) -> dict[str, np.ndarray]:
        """Return ``q`` filled with ``initial_value``."""
        return {"q": self.value_array(self.initial_value)}

    def update_batch(self, arrays: dict[str, np.ndarray], batch: TransitionBatch) -> None:
        """Move each cell's ``Q`` towards its target by :meth:`rates` of the error, in place."""
        q = arrays["q"]
        at = batch.cells(q)
        error = batch.rewards + self.bootstrap(q, batch) - q.ravel()[at]
        q.ravel()[at] += self.rates(error) * error

    def rates(self, error: np.ndarray) -> np.ndarray | float:
        """Return the learning rate applied to each temporal-difference error (``alpha``)."""
        return self.alpha


class HystereticQ(IndependentQ):
    """Learn by hysteretic Q-learning: independent Q-learning with rate ``alpha`` for
    non-negative TD errors and ``beta < alpha`` for negative ones, so that a partner's exploration
    (bad news) is forgiven.

    Args:
        alpha: the rate for increases, in ``(0, 1]``.
        beta: the rate for decreases, in ``[0, alpha)``.
        initial_value, env, share, gamma, exploration, seed: see :class:`IndependentQ`.

    Raises:
        ValueError: a bad hyperparameter, named.
    """

    name = "hysteretic_q"
    hyperparameter_names = ("gamma", "alpha", "beta", "initial_value")

    def __init__(self, env, *, alpha: float = 0.1, beta: float = 0.01, **kwargs) -> None:
        alpha = check.number("alpha", alpha, 0.0, 1.0, low_open=True)
        self.beta = check.number("beta", beta, 0.0, alpha, high_open=True)
        super().__init__(env, alpha=alpha, **kwargs)

    def rates(self, error: np.ndarray) -> np.ndarray:
        """Return ``alpha`` for each non-negative error and ``beta`` for each negative one."""
        return np.where(error >= 0, self.alpha, self.beta)


class DistributedQ(TabularLearner):
    """Learn by distributed Q-learning (Lauer & Riedmiller 2000)::

        Q(s, a) <- max(Q(s, a), r + gamma * max_a' Q(s', a'))
        pi(s)   <- a   only if the new Q(s, a) exceeds max_a' Q(s, a') before the update

    ``greedy_controller()`` and greedy ``act`` use the policy table ``pi`` (initially action 0), not
    ``argmax Q``: among equally good optima, the first one found stays, so agents coordinate.

    Negative rewards. Lauer & Riedmiller start ``Q`` at 0, which is a lower bound of every value
    only when rewards are non-negative; the max update can only raise ``Q``, so a start above a true
    value is never corrected (an action that always loses would look as good as one that scores 0).
    Here ``Q`` starts at ``-inf`` ("no estimate": the first target is taken) and a next state
    without any estimate is valued at the lower bound ``reward_min / (1 - gamma)`` of every return,
    so that the update equals theirs started from that bound:

    - ``reward_min`` a number: a known lower bound of the rewards (0 reproduces Lauer & Riedmiller
      exactly); a smaller observed reward raises ValueError. ``-inf`` suits tasks whose episodes
      all terminate (one-step games), where no bootstrap is needed.
    - ``reward_min=None`` (default): the smallest reward observed so far is used. Estimates made
      before the smallest reward was first seen may be optimistic; on the hexapod that reward (a
      fall) comes within the first few exploratory steps.

    Args:
        reward_min: see above.
        env, share, gamma, exploration, seed: see :class:`agents.base.TabularLearner`.

    Raises:
        ValueError: a bad hyperparameter, named; while learning, a reward below a given
            ``reward_min``.
    """

    name = "distributed_q"
    hyperparameter_names = ("gamma", "reward_min")

    def __init__(self, env, *, reward_min: float | None = None, **kwargs) -> None:
        self.reward_min = None
        if reward_min is not None:
            self.reward_min = check.number(
                "reward_min", reward_min, -np.inf, np.inf, high_open=True, infinite=True
            )
        super().__init__(env, **kwargs)

    def initial_arrays(self) -> dict[str, np.ndarray]:
        """Return ``q`` filled with ``-inf`` (no estimate) and the policy table ``policy`` with
        action 0."""
        return {"q": self.value_array(-np.inf), "policy": np.zeros(self.layout.n_rows, np.int64)}

    def initial_scalars(self) -> dict[str, float]:
        """Return ``reward_low``, the reward bound in use (the smallest seen, for
        ``reward_min=None``)."""
        return {"reward_low": np.inf if self.reward_min is None else self.reward_min}

    def greedy_actions(self, arrays: dict[str, np.ndarray], rows: np.ndarray) -> np.ndarray:
        """Return the policy table's action of each stacked row (not ``argmax Q``)."""
        return arrays["policy"][rows]

    def update_batch(self, arrays: dict[str, np.ndarray], batch: TransitionBatch) -> None:
        """Raise each cell's ``Q`` to its target, and take its action into the policy table where
        the target beats the row's best value before the update, in place."""
        q, policy = arrays["q"], arrays["policy"]
        floor = self._reward_low(arrays["reward_low"], batch) / (1 - self.gamma)
        target = batch.rewards + self.bootstrap(q, batch, floor)
        improved = target > row_max(q, batch.rows)
        at = batch.cells(q)
        q.ravel()[at] = np.maximum(q.ravel()[at], target)
        policy[batch.rows[improved]] = batch.actions[improved]

    def _reward_low(self, low: np.ndarray, batch: TransitionBatch) -> np.ndarray:
        """Return ``[B]`` the reward bound of each transition's run after this batch's rewards
        (``low`` is ``[n_runs]``): kept up to date for ``reward_min=None``, checked against
        ``reward_min`` otherwise.

        Raises:
            ValueError: a reward below a given ``reward_min``.
        """
        runs = batch.runs
        if self.reward_min is None:
            np.minimum.at(low, runs, batch.rewards)
        elif batch.rewards.min() < self.reward_min:
            raise ValueError(
                f"reward_min: a reward of {batch.rewards.min()} was observed below reward_min="
                f"{self.reward_min}; pass a lower bound of the env's rewards (or None)"
            )
        return low[runs]
