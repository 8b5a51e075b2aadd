"""What a reproduction spends, and the paper's fixed settings.

The paper's experiments have fixed sizes (3000 steps of cooperative Q-learning, four 100-step
windows); a budget only sets how hard the GA may try, how many seeds the baselines get and how long
the slow learners train.
"""

from __future__ import annotations

from dataclasses import dataclass

from benchmarks.kafka_seeds import EPISODES, HORIZON, START

KAFKA_STEPS = EPISODES * HORIZON
"""The paper's run: 300 episodes of 10 steps from BCBCBC, 3000 time steps."""

WINDOW = 100
"""Steps per gait diagram of Figure 6."""

WINDOW_STARTS = (0, 1000, 2000, KAFKA_STEPS - WINDOW)
"""Where the four windows of Figure 6 begin."""

PAPER_REACH = 0.984
"""The paper's Figure 3: phi_tripod reaches the tripod from 98.4% of the initial conditions."""

PAPER_SPEED = 6.0
"""The paper's Figure 5: the learned speed, "around 6 click/time-step" (the tripod's)."""

__all__ = [
    "BUDGETS",
    "KAFKA_STEPS",
    "PAPER_REACH",
    "PAPER_SPEED",
    "START",
    "WINDOW",
    "WINDOW_STARTS",
    "Budget",
]


@dataclass(frozen=True)
class Budget:
    """The effort of one reproduction."""

    name: str
    generations: int
    """The GA's generation cap (it stops earlier at the symmetry bound)."""
    seeds: int
    """Seeds per tabular learner in the baselines (``--n-seeds`` overrides it)."""
    slow_seeds: int
    """At most this many seeds for the slow learners (the DQNs)."""
    slow_steps: int
    """Training steps of the slow learners (the others always get the paper's 3000)."""
    eval_steps: int
    """Steps of the greedy rollout that measures a controller's long-run speed."""


BUDGETS = {
    "full": Budget("full", generations=300, seeds=20, slow_seeds=10, slow_steps=KAFKA_STEPS,
                   eval_steps=1000),
    "quick": Budget("quick", generations=100, seeds=3, slow_seeds=1, slow_steps=1000,
                    eval_steps=1000),
    "smoke": Budget("smoke", generations=10, seeds=2, slow_seeds=1, slow_steps=200,
                    eval_steps=100),
}  # fmt: skip
"""``full`` (the default), ``--quick`` (about a minute on 2 cores) and ``--smoke`` (seconds, for
tests: the real code path on budgets too small to mean anything)."""
