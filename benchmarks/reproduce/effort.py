"""How much a reproduction spends, and the paper's fixed settings.

An :class:`Effort` sets every budget of a run: the GA's generations and sweeps on Cruse, every
learner's training steps and seeds (baselines, sensitivity study, noise and damage), the long runs
that measure speed, and the physics stage's walks, seeds, agreement pairs and GIF. What the paper
fixes stays fixed: Figure 5's run of 3000 steps (:data:`benchmarks.reproduce.kafka.STEPS`), Figure
6's four 100-step windows, and the paper's figures the report compares with.
"""

from __future__ import annotations

from dataclasses import dataclass

from benchmarks.reproduce.kafka import STEPS

WINDOW = 100
"""Steps per gait diagram of Figure 6."""

WINDOW_STARTS = (0, 1000, 2000, STEPS - WINDOW)
"""Where the four windows of Figure 6 begin."""

PAPER_REACH = 0.984
"""The paper's Figure 3: phi_tripod reaches the tripod from 98.4% of the initial conditions."""

PAPER_SPEED = 6.0
"""The paper's Figure 5: the learned speed, "around 6 click/time-step" (the tripod's)."""


@dataclass(frozen=True)
class Effort:
    """The effort of one reproduction."""

    name: str
    generations: int
    """The GA's generation cap on Cruse (it stops earlier at the symmetry bound)."""
    sweeps: int
    """At most this many sweeps of the local search past the bound (it stops at 4096/4096)."""
    steps: int
    """Training steps of every learner in the baselines, the sensitivity study and under damage
    (the paper's 3000 but in smoke tests; Figure 5's run always has the paper's 3000)."""
    seeds: int
    """Seeds per tabular learner in the baselines (``--n-seeds`` overrides it)."""
    dqn_seeds: int
    """At most this many seeds for each DQN baseline."""
    dqn_steps: int
    """Training steps of each DQN baseline (the paper's 3000 in a full run)."""
    long_run_steps: int
    """Steps over which a controller's long-run speed is measured."""
    sensitivity_seeds: int
    """Seeds per setting of the sensitivity study."""
    damage_seeds: int
    """Seeds per learner and variant under noise and damage (the GA gets a fifth of them)."""
    damage_generations: int
    """Generations of the GA (speed fitness) per damaged variant."""
    body_steps: int
    """Steps of a walk on the MuJoCo body: the tripods' and every controller's long run there."""
    physics_seeds: int
    """Seeds per tabular learner of the paper's experiment learned on the body (0: none)."""
    transfer_seeds: int
    """At most this many of the baselines' seeds per tabular learner walked on the body (0:
    none)."""
    agreement_pairs: int
    """Random (joint state, joint action) pairs on which the model and the body are compared, per
    number of zones (0: none)."""
    gif_steps: int
    """Decision steps of the GIF of the DP tripod on the belt (0: none)."""


EFFORTS = {
    "full": Effort("full", generations=300, sweeps=20, steps=STEPS, seeds=20, dqn_seeds=10,
                   dqn_steps=STEPS, long_run_steps=1000, sensitivity_seeds=100,
                   damage_seeds=10, damage_generations=120, body_steps=100,
                   physics_seeds=5, transfer_seeds=20, agreement_pairs=2000, gif_steps=8),
    "quick": Effort("quick", generations=20, sweeps=2, steps=STEPS, seeds=5, dqn_seeds=1,
                    dqn_steps=500, long_run_steps=300, sensitivity_seeds=20, damage_seeds=1,
                    damage_generations=5, body_steps=100, physics_seeds=0,
                    transfer_seeds=0, agreement_pairs=0, gif_steps=0),
    "smoke": Effort("smoke", generations=4, sweeps=2, steps=200, seeds=2, dqn_seeds=1,
                    dqn_steps=200, long_run_steps=50, sensitivity_seeds=2, damage_seeds=2,
                    damage_generations=2, body_steps=12, physics_seeds=2,
                    transfer_seeds=2, agreement_pairs=20, gif_steps=1),
}  # fmt: skip
"""``full`` (the default), ``--quick`` (seconds on 2 cores: every stage, few seeds; of the physics,
only the tripods walking on the body) and ``--smoke`` (for tests: the real code path on budgets too
small to mean anything)."""
