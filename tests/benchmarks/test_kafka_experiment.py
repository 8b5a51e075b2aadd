"""The paper's Kafka experiment (section 5) for every tabular learner, on the simulated treadmill.

300 episodes of 10 steps from BCBCBC, one table per leg role, a linear ``p_explore`` from 1 to 0;
then the greedy controller's 10-step return from BCBCBC, against the dynamic-programming optimum
(60 clicks) and random lookup tables. ``hexapod reproduce`` runs the same over more seeds.
"""

from __future__ import annotations

from functools import cache

import numpy as np
import pytest

from agents.callbacks import CurveRecorder
from agents.registry import TABULAR_LEARNERS
from benchmarks.reproduce.kafka import (
    EPISODES,
    HORIZON,
    LEARNER_OPTIONS,
    START,
    STEPS,
    greedy_return,
    random_controller,
)
from benchmarks.reproduce.training import kafka_spec
from benchmarks.sweep import runner
from hexapod_envs import kafka_v0
from hexapod_envs.analysis.optimal import best_return

SEEDS = dict.fromkeys(TABULAR_LEARNERS, range(20))


@cache
def optimum() -> float:
    return best_return(kafka_v0.parallel_env().model, START, HORIZON)


@cache
def fractions(name: str) -> np.ndarray:
    """The greedy 10-step return as a fraction of the optimum, per seed."""
    if name == "random":
        controllers = [random_controller(seed) for seed in range(10)]
    else:
        specs = [kafka_spec(name, LEARNER_OPTIONS, s, STEPS, 300) for s in SEEDS[name]]
        trained, _ = runner.train_batch(specs)  # as the reproduction's baselines learn them
        controllers = [learner.greedy_controller() for learner, _ in trained]
    return np.array([greedy_return(c) for c in controllers]) / optimum()


def test_the_experiment_is_the_papers():
    assert optimum() == pytest.approx(60.0)
    recorder = CurveRecorder()
    spec = kafka_spec("cooperative_q", LEARNER_OPTIONS, 0, STEPS, 300)  # Figure 5's run
    env, learner = runner.build(spec)
    learner.learn(env, **spec.budget, callbacks=[recorder])
    assert (learner.num_episodes, learner.num_timesteps) == (EPISODES, EPISODES * HORIZON)
    curves = recorder.arrays()
    assert (curves["episode_length"] == HORIZON).all()
    np.testing.assert_allclose(curves["step_p_explore"], 1 - np.arange(3000) / 3000)
    assert {key: q.shape for key, q in learner.q.items()} == dict.fromkeys(
        ("front", "centre", "rear"), (3**6, 2)
    )


@pytest.mark.parametrize("name", TABULAR_LEARNERS)
def test_no_learner_beats_the_optimum_and_every_one_beats_random_tables(name):
    learned = fractions(name)
    assert learned.max() <= 1 + 1e-9
    assert learned.mean() > fractions("random").mean() + 0.8  # random tables fall: about -0.9


def test_cooperative_q_walks_but_well_below_the_optimum():
    # measured: about 0.3 of the optimum (seeds 0-19: 0.26, 16 of them above 0), far above random
    # tables (-0.9) and below the other learners: its bootstrap on the last next state seen, with
    # the other legs exploring, spoils the values that r_max makes optimistic
    coop = fractions("cooperative_q")
    assert 0.15 < coop.mean() < 0.6
    assert (coop > 0).sum() >= 12


def test_the_optimistic_learners_reach_the_optimum():
    assert (fractions("distributed_q") > 1 - 1e-9).sum() >= 8
    assert np.mean([fractions(name).mean() for name in TABULAR_LEARNERS]) > 0.5
