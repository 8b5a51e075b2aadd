"""FMQ and lenient Q-learning, the built-in learners against miscoordination: their rules checked
over whole tables, the leniency draws' determinism and distribution, and every bad input (the
surface every tabular learner shares is tested in test_learners.py, batching in test_batched.py,
the games of their papers in test_matrix_games.py)."""

from __future__ import annotations

import numpy as np

from agents.batched import learn_seeds
from agents.fmq import FMQ
from agents.lenient_q import LenientQ, counter_uniforms
from agents.registry import LEARNERS, TABULAR_LEARNERS
from hexapod_envs import kafka_v0


def test_both_are_registered_tabular_learners_by_name():
    assert TABULAR_LEARNERS[-2:] == ("fmq", "lenient_q")
    assert LEARNERS["fmq"] is FMQ and LEARNERS["lenient_q"] is LenientQ


def test_the_papers_defaults():
    env = kafka_v0.parallel_env()
    assert FMQ(env).hyperparameters() == {"gamma": 0.9, "alpha": 0.9, "weight": 10.0}
    assert LenientQ(env).hyperparameters() == {
        "gamma": 0.9,
        "alpha": 0.1,
        "max_temperature": 50.0,
        "decay": 0.995,
        "lenience": 1.0,
        "initial_value": 0.0,
    }


def test_fmq_acts_greedily_on_q_plus_the_weighted_frequency_of_the_best_reward():
    env = kafka_v0.parallel_env(init="random")
    learner = FMQ(env, share="roles", seed=2, alpha=0.3, weight=2.0).learn(env, steps=2000)
    q, r_max, plays, at_max = (learner.tables(k) for k in ("q", "r_max", "plays", "at_max"))
    controller = learner.greedy_controller()
    for key, table in controller.tables.items():
        seen = plays[key] > 0
        frequency = np.where(seen, at_max[key] / np.where(seen, plays[key], 1.0), 0.0)
        ev = q[key] + 2.0 * frequency * np.where(seen, r_max[key], 0.0)
        np.testing.assert_array_equal(table, np.argmax(ev, axis=1))
        assert (at_max[key] <= plays[key]).all() and (at_max[key][seen] >= 1).all()
        assert np.isneginf(r_max[key][~seen]).all() and (q[key][~seen] == 0).all()
    assert sum(p.sum() for p in plays.values()) == 2000 * len(env.possible_agents)


def test_lenient_q_never_lowers_q_while_leniency_is_total_and_averages_once_cold():
    env = kafka_v0.parallel_env(init="random")
    optimist = LenientQ(env, share="roles", seed=3, max_temperature=1e6, decay=1.0)
    optimist.learn(env, steps=1500)
    cold = LenientQ(env, share="roles", seed=3, max_temperature=1e-300)
    independent = LEARNERS["independent_q"](env, share="roles")
    independent.rng.bit_generator.state = cold.rng.bit_generator.state  # after the key's draw
    cold.learn(env, steps=1500)
    independent.learn(env, steps=1500)
    for key in independent.q:  # leniency 0: every error counts, as in independent Q-learning
        np.testing.assert_array_equal(cold.q[key], independent.q[key])
    # leniency 1: only increases, so no value falls below the initial 0 (rewards can be < 0)
    assert all((table >= 0).all() for table in optimist.q.values())
    assert any((table < 0).any() for table in independent.q.values())


def test_the_share_of_negative_errors_ignored_is_the_leniency():
    env = kafka_v0.parallel_env(init="random")
    learner = LenientQ(env, share="roles", seed=0, lenience=0.02, decay=1.0)  # leniency 0.632
    hits = []
    for _ in range(4000):
        rows = learner.rng.integers(0, learner.layout.n_rows, 64)
        draws = counter_uniforms(int(learner.scalars["leniency_key"]), rows, 0)
        hits.append(draws > learner.leniency(np.zeros(64)))
    applied = np.mean(hits)
    assert abs(applied - np.exp(-1.0)) < 0.01


def test_counter_uniforms_are_uniform_and_depend_only_on_their_words():
    words = np.arange(200_000)
    u = counter_uniforms(7, words, 3)
    assert u.min() >= 0.0 and u.max() < 1.0
    counts, _ = np.histogram(u, bins=20, range=(0, 1))
    assert np.abs(counts / u.size - 0.05).max() < 0.003
    assert abs(np.corrcoef(u[:-1], u[1:])[0, 1]) < 0.01
    np.testing.assert_array_equal(counter_uniforms(7, words[::-1], 3), u[::-1])
    assert (counter_uniforms(8, words, 3) != u).mean() > 0.999
    assert (counter_uniforms(7, words, 4) != u).mean() > 0.999


def test_lenient_runs_differ_by_seed_and_repeat_by_seed():
    a, b, again = learn_seeds("lenient_q", "Kafka", [1, 2, 1], steps=400, share="roles")
    assert a.scalars["leniency_key"] != b.scalars["leniency_key"]
    assert a.arrays["q"].tobytes() == again.arrays["q"].tobytes()
    assert a.arrays["q"].tobytes() != b.arrays["q"].tobytes()
