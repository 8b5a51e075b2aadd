"""RobotBatch's two stepping paths and its failure sampler (hexapod_envs/simulator.py)."""

import numpy as np
import pytest

from hexapod_envs import Basis, Discretization, HexapodConfig, HexapodModel
from hexapod_envs.simulator import FailureSampler, RobotBatch

NOISY = {
    "slip": {"p_fail": 0.2, "slip_std": 0.3},
    "integer-4zones": {"p_fail": 0.1, "odometer": "integer", "zones": 4, "coupling": "sparse"},
    "goto": {"basis": "goto", "p_fail": 0.2},
    "faults": {"p_fail": 0.3, "faults": {"L2": "stuck", "R3": "lifted"}, "fall_penalty": 0.5},
    "uncompiled": {"n_pairs": 4, "p_fail": 0.1, "slip_std": 0.1},
    "goto-2zones": {
        "zones": Discretization("AB", ("front", "back")),
        "basis": "goto",
        "p_fail": 0.3,
    },
    "custom-basis": {"basis": Basis("backwards", [[2, 0], [0, 1], [1, 2]]), "p_fail": 0.2},
}


@pytest.mark.parametrize("options", NOISY.values(), ids=NOISY.keys())
def test_step_one_equals_step_joint(options):
    """The scalar path of a batch of one draws and computes exactly what the array path does."""
    model = HexapodModel(HexapodConfig(**options))
    arrays, scalars = RobotBatch(model, 1), RobotBatch(model, 1)
    rng_a, rng_s = np.random.default_rng(3), np.random.default_rng(3)
    arrays.reset(rng_a)
    scalars.reset(rng_s)
    actions = np.random.default_rng(1).integers(0, model.n_joint_actions, 1500)
    for joint in actions:
        outcome = arrays.step_joint(np.array([joint]), rng_a)
        reward, clicks, fallen = scalars.step_one(int(joint), rng_s)
        assert (reward, clicks, fallen) == (
            outcome.reward[0],
            outcome.clicks[0],
            bool(outcome.fallen[0]),
        )
        assert scalars.state[0] == arrays.state[0]
        assert scalars.odometer[0] == arrays.odometer[0]
    assert rng_a.bit_generator.state == rng_s.bit_generator.state


@pytest.mark.parametrize("p", [0.0, 0.1, 0.5, 0.9, 1.0])
def test_failures_are_independent_per_leg(p):
    sampler = FailureSampler(6, p)
    bits = sampler.bits(sampler.draw(np.random.default_rng(0), 200_000))
    np.testing.assert_allclose(bits.mean(axis=0), p, atol=0.005)
    # independence: the joint frequency of two legs failing is the product
    np.testing.assert_allclose((bits[:, 0] & bits[:, 5]).mean(), p * p, atol=0.005)


@pytest.mark.parametrize(("n_legs", "p"), [(6, 0.1), (6, 0.5), (4, 0.03), (8, 0.9), (6, 1.0)])
def test_the_alias_tables_give_every_mask_its_probability(n_legs, p):
    """Summed over the columns, the halves that draw each mask: its probability, to within the
    documented 2 ** (n_legs - 33)."""
    sampler = FailureSampler(n_legs, p)
    shift = FailureSampler.BITS - n_legs
    share = np.zeros(2**n_legs)
    for c, bound in enumerate(sampler.bound.tolist()):
        kept = bound - (c << shift)  # the halves of column c below its bound
        share[sampler.pick[2 * c + 1]] += kept / 2**32
        share[sampler.pick[2 * c]] += ((1 << shift) - kept) / 2**32
    failures = np.array([bin(m).count("1") for m in range(2**n_legs)])
    exact = p**failures * (1 - p) ** (n_legs - failures)
    np.testing.assert_allclose(share, exact, rtol=0, atol=2.0 ** (n_legs - 33))


def test_draw_one_is_draw_of_one():
    sampler = FailureSampler(6, 0.3)
    rng_a, rng_b = np.random.default_rng(7), np.random.default_rng(7)
    drawn = [sampler.draw_one(rng_a) for _ in range(500)]
    np.testing.assert_array_equal(drawn, np.concatenate([sampler.draw(rng_b, 1) for _ in drawn]))
