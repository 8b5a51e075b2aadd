"""Tabular learners batched over seeds (agents.batched): every result bit for bit that of separate
``learn()`` runs on the PettingZoo env, for every learner, shared and unshared tables, Kafka and
Cruse (random starts), both budgets, and the team returns their CurveRecorders record; the
generator arithmetic it rests on; which learners and envs are batched; every bad input."""

from __future__ import annotations

import numpy as np
import pytest

import agents.training as training
from agents.base import row_argmax, row_max
from agents.batched import batchable, learn_seeds
from agents.callbacks import CurveRecorder
from agents.ga import GeneticAlgorithm
from agents.q_learning import CooperativeQ, HystereticQ
from agents.registry import LEARNERS as REGISTRY
from agents.registry import TABULAR_LEARNERS
from agents.schedules import ConstantSchedule, ExponentialSchedule, LinearSchedule
from agents.training import draw_block
from benchmarks.reproduce.kafka import EPISODES, HORIZON, greedy_return, hyperparameters
from hexapod_envs.parallel import HexapodParallelEnv
from hexapod_envs.presets import PRESETS

LEARNERS = {name: REGISTRY[name] for name in TABULAR_LEARNERS}
SEEDS = (0, 5, 17)
BUDGETS = {"Kafka": {"steps": 305}, "Cruse": {"steps": 250}}  # both end inside an episode


def env_kwargs(env) -> dict:
    if isinstance(env, str):
        return {**PRESETS[env].kwargs, "max_cycles": PRESETS[env].max_cycles}
    return dict(env)


def separate(name, env, seed, budget, reset_options=None, callbacks=None, **hyperparameters):
    """The reference: one ordinary learner, learned on its own PettingZoo env."""
    parallel = HexapodParallelEnv(**env_kwargs(env))
    learner = LEARNERS[name](parallel, seed=seed, **hyperparameters)
    return learner.learn(parallel, reset_options=reset_options, callbacks=callbacks, **budget)


def assert_identical(got, want) -> None:
    assert type(got) is type(want)
    assert got.arrays.keys() == want.arrays.keys()
    for key, array in want.arrays.items():
        assert got.arrays[key].dtype == array.dtype and got.arrays[key].shape == array.shape
        assert got.arrays[key].tobytes() == array.tobytes(), key  # bits, signed zeros included
    assert got.scalars == want.scalars
    assert (got.num_timesteps, got.num_episodes, got.budget) == (
        want.num_timesteps,
        want.num_episodes,
        want.budget,
    )
    assert got.rng.bit_generator.state == want.rng.bit_generator.state
    assert got.seed == want.seed and got.hyperparameters() == want.hyperparameters()
    got_tables, want_tables = got.greedy_controller().tables, want.greedy_controller().tables
    assert got_tables.keys() == want_tables.keys()
    for key, table in want_tables.items():
        np.testing.assert_array_equal(got_tables[key], table)


def check(name, env, budget, seeds=SEEDS, reset_options=None, **hyperparameters):
    got = learn_seeds(name, env, seeds, reset_options=reset_options, **budget, **hyperparameters)
    assert len(got) == len(seeds)
    for seed, learner in zip(seeds, got, strict=True):
        assert_identical(
            learner, separate(name, env, seed, budget, reset_options, **hyperparameters)
        )
    return got


# -- the generator arithmetic ----------------------------------------------------------------------
@pytest.mark.parametrize("seed", [0, 1, 12345])
@pytest.mark.parametrize("steps", [1, 3, 10, 100])
def test_a_block_of_draws_is_the_successive_draws(seed, steps):
    one, block = np.random.default_rng(seed), np.random.default_rng(seed)
    for rng in (one, block):  # as learn(): the episode's env seed first
        rng.random()
    successive = np.stack([one.random((2, 6)) for _ in range(steps)])
    out = np.empty((steps, 2, 6))
    assert draw_block(block, out) is out
    assert out.tobytes() == successive.tobytes()
    assert block.bit_generator.state == one.bit_generator.state
    assert block.random() == one.random()


@pytest.mark.parametrize("block", [12, 13, 40, 1 << 20])
def test_seed_streams_give_each_generator_its_successive_draws(monkeypatch, block):
    monkeypatch.setattr(training, "BLOCK_DOUBLES", block * 3)  # so each seed holds `block`
    takes = [1, 12, 12, 5, 1, 12, 12, 12, 1, 12]
    streams = training.SeedStreams(
        [np.random.default_rng(s) for s in (0, 1, 2)], total=sum(takes), longest=12
    )
    got = [streams.take(k).copy() for k in takes]
    for i, seed in enumerate((0, 1, 2)):
        one = np.random.default_rng(seed)
        for k, taken in zip(takes, got, strict=True):
            assert taken[:, i].tobytes() == one.random(k).tobytes()
        assert streams.generators[i].bit_generator.state == one.bit_generator.state


@pytest.mark.parametrize("repeats", [1, 3, 5000])
def test_row_max_and_argmax_keep_the_element_numpy_keeps(repeats):
    special = np.array([0.0, -0.0, np.nan, np.inf, -np.inf, 1.0, -1.0, 5e-324, -5e-324, 12.0])
    a, b = np.meshgrid(special, special)
    pairs = np.tile(np.stack([a.ravel(), b.ravel()], axis=-1), (repeats, 1))
    rng = np.random.default_rng(repeats)
    for rows in (np.arange(len(pairs)), rng.integers(0, len(pairs), size=3 * len(pairs))):
        assert row_max(pairs, rows).tobytes() == pairs[rows].max(axis=-1).tobytes()
        assert row_argmax(pairs, rows).tobytes() == np.argmax(pairs[rows], axis=-1).tobytes()
    wide = rng.normal(size=(repeats, 4))
    wide[::7, 1] = np.nan
    rows = rng.integers(0, repeats, size=2 * repeats)
    assert row_max(wide, rows).tobytes() == wide[rows].max(axis=-1).tobytes()
    assert row_argmax(wide, rows).tobytes() == np.argmax(wide[rows], axis=-1).tobytes()


# -- identical to separate runs --------------------------------------------------------------------
@pytest.mark.parametrize("preset", ["Kafka", "Cruse"])
@pytest.mark.parametrize("share", ["roles", None])
@pytest.mark.parametrize("name", sorted(LEARNERS))
def test_every_learner_equals_its_separate_runs(name, share, preset):
    check(name, preset, BUDGETS[preset], share=share)


@pytest.mark.parametrize("preset", ["Kafka", "Cruse"])
@pytest.mark.parametrize("name", sorted(LEARNERS))
def test_one_seed_equals_its_separate_run(name, preset):
    """One seed steps as Python scalars and updates in one round wherever its learner does."""
    check(name, preset, BUDGETS[preset], seeds=(3,), share="roles")


def test_the_papers_experiment_equals_the_projects_runs():
    seeds = [0, 7]
    got = learn_seeds(
        "cooperative_q",
        "Kafka",
        seeds,
        steps=EPISODES * HORIZON,
        share="roles",
        gamma=0.9,
        exploration=LinearSchedule(1.0, 0.0),
    )
    for seed, learner in zip(seeds, got, strict=True):
        budget = {"steps": EPISODES * HORIZON}
        want = separate("cooperative_q", "Kafka", seed, budget, **hyperparameters())
        assert_identical(learner, want)
        assert (learner.num_episodes, learner.num_timesteps) == (EPISODES, EPISODES * HORIZON)
        assert greedy_return(learner.greedy_controller()) == greedy_return(want.greedy_controller())


@pytest.mark.parametrize(
    ("name", "hyperparameters"),
    [
        ("cooperative_q", {"gamma": 0.5, "initial_value": 5.0}),
        ("independent_q", {"alpha": 0.3, "initial_value": 1.0, "gamma": 0.0}),
        ("hysteretic_q", {"alpha": 0.2, "beta": 0.05}),
        ("distributed_q", {"reward_min": -12.0}),
        ("distributed_q", {"reward_min": -np.inf}),
    ],
)
def test_hyperparameters_schedules_and_an_episode_budget(name, hyperparameters):
    check(
        name,
        "Kafka",
        {"episodes": 7},
        share="roles",
        exploration=ExponentialSchedule(0.9, 0.05),
        **hyperparameters,
    )


def test_other_variants_of_the_env_and_reset_options():
    four_actions = {  # goto basis: 4 actions per leg, so rows of 4 values
        "n_pairs": 2,
        "zones": 4,
        "basis": "goto",
        "coupling": "sparse",
        "init": "random",
        "obs_type": "index",
        "max_cycles": 7,
    }
    check("distributed_q", four_actions, {"steps": 60}, share="roles")
    faulty = {"faults": {"L2": "stuck"}, "odometer": "integer", "fall_penalty": 2.0}
    check("hysteretic_q", {**env_kwargs("Kafka"), **faulty}, {"steps": 80})
    check("cooperative_q", "Kafka", {"episodes": 4}, reset_options={"init": "random"})
    check("independent_q", "Cruse", {"episodes": 2}, reset_options={"init": "ABDDCC"})


@pytest.mark.parametrize("preset", ["Kafka", "Cruse"])
@pytest.mark.parametrize("name", sorted(LEARNERS))
def test_noisy_envs_equal_their_separate_runs(name, preset):
    """Action failures and slip: each robot draws from its own episode's generator, as its env."""
    noisy = {**env_kwargs(preset), "p_fail": 0.1, "slip_std": 0.05}
    check(name, noisy, BUDGETS[preset], share="roles")
    check(name, {**noisy, "odometer": "integer"}, {"episodes": 3}, seeds=(4,), share="roles")


def test_seeds_are_independent_of_their_batch():
    alone = learn_seeds("distributed_q", "Cruse", [9], steps=120, share="roles")[0]
    together = learn_seeds("distributed_q", "Cruse", [3, 9, 9], steps=120, share="roles")
    for learner in together[1:]:
        assert_identical(learner, alone)


def test_long_episodes_are_drawn_in_blocks(monkeypatch):
    monkeypatch.setattr(training, "BLOCK_DOUBLES", 3 * 2 * 6 * len(SEEDS))  # blocks of 3 steps
    check("cooperative_q", "Cruse", {"steps": 210}, share="roles")


def test_the_learners_returned_are_ordinary(tmp_path):
    parallel = HexapodParallelEnv(**env_kwargs("Kafka"))
    learner = learn_seeds("hysteretic_q", "Kafka", [4], steps=55, share="roles")[0]
    learner.save(tmp_path / "hysteretic.npz")
    loaded = HystereticQ.load(tmp_path / "hysteretic.npz", parallel)
    want = separate("hysteretic_q", "Kafka", 4, {"steps": 55}, share="roles")
    for each in (learner, loaded, want):  # continuing after the batch is continuing the run
        each.learn(parallel, steps=33)
    assert_identical(learner, want)
    assert_identical(loaded, want)


def test_a_reward_below_reward_min_raises_as_in_the_separate_run():
    with pytest.raises(ValueError, match="reward_min"):
        separate("distributed_q", "Kafka", 0, {"steps": 100}, reward_min=0.0)
    with pytest.raises(ValueError, match="reward_min"):
        learn_seeds("distributed_q", "Kafka", [0], steps=100, reward_min=0.0)


ROUNDING = {"zones": 4, "clicks_per_stroke": 10.0, "fall_penalty": 0.3}
"""Rewards of 10/3 clicks and penalties of 0.3 strokes: returns whose sums and means round."""


# -- the team returns of the learning curves -----------------------------------------------------
@pytest.mark.parametrize(
    ("name", "env", "budget", "reset_options"),
    [
        ("cooperative_q", "Kafka", {"episodes": 12}, None),
        ("independent_q", "Kafka", {"steps": 305}, {"init": "random"}),  # the last episode is cut
        ("distributed_q", "Cruse", {"steps": 250}, None),
        ("hysteretic_q", ROUNDING, {"steps": 90}, None),
    ],
)  # fmt: skip
def test_the_returns_are_those_the_separate_runs_recorders_record(name, env, budget, reset_options):
    kwargs = {**env_kwargs(env), "max_cycles": 7} if isinstance(env, dict) else env
    learners, returns = learn_seeds(
        name, kwargs, SEEDS, reset_options=reset_options, **budget, record="returns", share="roles"
    )
    assert returns.dtype == np.float64 and returns.shape[0] == len(SEEDS)
    for seed, learner, got in zip(SEEDS, learners, returns, strict=True):
        recorder = CurveRecorder()
        want = separate(name, kwargs, seed, budget, reset_options, [recorder], share="roles")
        assert_identical(learner, want)
        assert got.tobytes() == np.asarray(recorder.episode_return).tobytes()
        assert returns.shape[1] == want.num_episodes
    assert len(np.unique(returns)) > 1


def test_a_budget_shorter_than_an_episode_records_no_return():
    _, returns = learn_seeds("cooperative_q", "Kafka", [0, 1], steps=9, record="returns")
    assert returns.shape == (2, 0)


@pytest.mark.parametrize("seeds", [[3], [0, 5, 17]])
def test_the_steps_are_those_the_separate_runs_took(seeds):
    learners, record = learn_seeds("hysteretic_q", "Kafka", seeds, steps=25, record="steps")
    assert {key: value.shape for key, value in record.items()} == dict.fromkeys(
        ("reward", "clicks", "fallen"), (len(seeds), 25)
    )
    for seed, learner, reward, clicks in zip(
        seeds, learners, record["reward"], record["clicks"], strict=True
    ):
        recorder = CurveRecorder()
        assert_identical(
            learner, separate("hysteretic_q", "Kafka", seed, {"steps": 25}, None, [recorder])
        )
        assert reward.tobytes() == np.asarray(recorder.step_reward).tobytes()
        np.testing.assert_allclose(np.cumsum(clicks), recorder.run_odometer(), atol=1e-9)
    assert len(np.unique(record["reward"])) > 1


def test_the_env_may_be_given_as_the_env_itself():
    parallel = HexapodParallelEnv(**env_kwargs("Cruse"))
    got = learn_seeds("independent_q", parallel, SEEDS, steps=150, share="roles")
    for seed, learner in zip(SEEDS, got, strict=True):
        assert_identical(
            learner, separate("independent_q", "Cruse", seed, {"steps": 150}, share="roles")
        )


# -- which learners and envs are batched -----------------------------------------------------------
class SteppedDifferently(HexapodParallelEnv):
    """A subclass that steps otherwise than its robots: not batched."""

    def step(self, actions):
        return super().step(actions)


class OtherBackend(HexapodParallelEnv):
    """A subclass that only chooses its backend: batched (on the kinematic one here)."""


NOT_BATCHED_ENVS = [
    {**env_kwargs("Cruse"), "terminate_on_fall": True},
    HexapodParallelEnv(terminate_on_fall=True),
]


def test_batchable_says_which_learners_and_envs_learn_seeds_takes():
    kafka, noisy = HexapodParallelEnv(**env_kwargs("Kafka")), NOT_BATCHED_ENVS[-1]
    for learner in [*LEARNERS, *LEARNERS.values()]:
        assert batchable(learner, kafka) and not batchable(learner, noisy), learner
    for env in ["Kafka", "Cruse", "HexapodGait", env_kwargs("Cruse"), {"zones": 4}, OtherBackend()]:
        assert batchable("hysteretic_q", env), env
    for env in NOT_BATCHED_ENVS:
        assert not batchable("distributed_q", env), env
        with pytest.raises(ValueError, match="learn_seeds needs"):
            learn_seeds("distributed_q", env, [0], steps=5)
    assert batchable(Subclassed, kafka)  # any TabularLearner: its update keeps the contract
    not_batched = ["ga", GeneticAlgorithm, REGISTRY["shared_dqn"], "dqn", None, 3]
    for learner in not_batched:
        assert not batchable(learner, kafka), learner
        with pytest.raises(ValueError, match="learner"):
            learn_seeds(learner, kafka, [0], steps=5)
    for env in (SteppedDifferently(), object(), 3):
        assert not batchable("cooperative_q", env)
        with pytest.raises(ValueError, match="env"):
            learn_seeds("cooperative_q", env, [0], steps=5)


@pytest.mark.parametrize(
    ("env", "match"), [("Kafka-v0", "preset"), ({"zones": 5}, "zones"), ({"colour": 1}, "colour")]
)
def test_batchable_raises_for_a_bad_env_as_learn_seeds_does(env, match):
    with pytest.raises(ValueError, match=match):
        batchable("cooperative_q", env)
    with pytest.raises(ValueError, match=match):
        learn_seeds("cooperative_q", env, [0], steps=5)


# -- bad input -------------------------------------------------------------------------------------
class Subclassed(CooperativeQ):
    """A subclass of a learner: batched like every TabularLearner."""


@pytest.mark.parametrize(
    ("arguments", "match"),
    [
        ({"learner": "dqn"}, "learner"),
        ({"learner": CooperativeQ(HexapodParallelEnv(), seed=0)}, "learner"),
        ({"env": "Kafka-v0"}, "env"),
        ({"env": 3}, "env"),
        ({"env": {**env_kwargs("Kafka"), "terminate_on_fall": True}}, "terminate_on_fall"),
        ({"env": {**env_kwargs("Kafka"), "obs_type": "onehot"}}, "Discrete"),
        ({"env": {"zones": 5}}, "zones"),
        ({"seeds": []}, "seeds"),
        ({"seeds": [0, -1]}, "seeds"),
        ({"seeds": [1.5]}, "seeds"),
        ({"seeds": [True]}, "seeds"),
        ({"seeds": [None]}, "seeds"),
        ({"seeds": None}, "seeds"),
        ({"seeds": "012"}, "seeds"),
        ({"steps": None}, "exactly one"),
        ({"episodes": 3}, "exactly one"),
        ({"steps": 0}, "steps"),
        ({"steps": 2.0}, "steps"),
        ({"steps": None, "episodes": True}, "episodes"),
        ({"reset_options": {"seed": 1}}, "reset_options"),
        ({"reset_options": "BCBCBC"}, "reset_options"),
        ({"reset_options": {"init": "BCBCBX"}}, "reset_options"),
        ({"seed": 3}, "seed"),
        ({"gamma": 1.0}, "gamma"),
        ({"share": "legs"}, "share"),
        ({"exploration": 0.1}, "exploration"),
        ({"record": "tables"}, r"^record: expected None or one of .*'steps'\), got 'tables'"),
        ({"record": True}, "record"),
    ],
)
def test_bad_input_raises_a_clear_error(arguments, match):
    call = {"learner": "cooperative_q", "env": "Kafka", "seeds": [0, 1], "steps": 10}
    call.update(arguments)
    with pytest.raises(ValueError, match=match):
        learn_seeds(call.pop("learner"), call.pop("env"), call.pop("seeds"), **call)


def test_a_constant_schedule_is_shared_by_every_seed():
    schedule = ConstantSchedule(0.25)
    got = check("independent_q", "Kafka", {"steps": 40}, exploration=schedule)
    assert all(learner.exploration is schedule for learner in got)
