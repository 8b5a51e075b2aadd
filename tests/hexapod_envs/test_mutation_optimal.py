"""The exact solver against an independent evaluation of its policy (gain and bias from the
policy's own Markov chain over every failure mask), its stopping rule, its starts, its bounds and
its progress bars."""

import math

import numpy as np
import pytest
from tqdm import tqdm

from hexapod_envs import analysis
from hexapod_envs.config import HexapodConfig
from hexapod_envs.model import HexapodModel


def make(**kwargs) -> HexapodModel:
    return HexapodModel(HexapodConfig(**kwargs))


def policy_chain(model: HexapodModel, policy: np.ndarray, p: float):
    """``[S, S]`` the transition matrix and ``[S]`` the expected reward of the joint ``policy``
    under ``p``, from :meth:`HexapodModel.step` over every failure mask."""
    n, legs = model.n_states, model.n_legs
    zones, actions = model.decode_state(np.arange(n)), model.decode_action(policy)
    chain, reward = np.zeros((n, n)), np.zeros(n)
    for bits in range(2**legs):
        mask = ((bits >> np.arange(legs)) & 1).astype(bool)
        weight = np.prod(np.where(mask, p, 1 - p))
        after, strokes, fallen = model.step(zones, actions, np.broadcast_to(mask, zones.shape))
        np.add.at(chain, (np.arange(n), model.encode_state(after)), weight)
        reward += weight * (model.clicks(strokes) - model.fall_clicks * fallen)
    return chain, reward


def gain_and_bias(chain: np.ndarray, reward: np.ndarray):
    """The gain ``P* r`` and the bias ``(I - P + P*)^-1 (I - P*) r`` of a Markov reward chain,
    ``P*`` the Cesaro limit (the limit of the lazy chain ``(P + I) / 2``)."""
    n = len(reward)
    limit = (chain + np.eye(n)) / 2
    for _ in range(20):  # 2 ** 20 steps
        limit = limit @ limit
        limit /= limit.sum(axis=1, keepdims=True)
    gain = limit @ reward
    bias = np.linalg.solve(np.eye(n) - chain + limit, reward - gain)
    return gain, bias - limit @ bias


@pytest.mark.parametrize(
    ("variant", "p", "tau"),
    [
        ({"basis": "goto"}, 0.3, 0.5),
        ({"basis": "goto", "faults": {"L2": "stuck"}}, 0.0, 0.5),
        ({"basis": "goto", "faults": {"L2": "stuck"}}, 0.2, 0.5),
        # increments that stand still for many sweeps before a better class is found: a stop on
        # the increments alone reported a gain of 1.0 (3 zones) or 0.75 (4 zones) where the
        # optimum is 1.2 or 6/7, at tau 0.5 (both) and 0.7 (4 zones)
        ({"basis": "cyclic"}, 0.0, 0.5),
        ({"basis": "cyclic", "zones": 4}, 0.0, 0.5),
        ({"basis": "cyclic", "zones": 4}, 0.0, 0.7),
    ],
)
def test_the_policy_earns_the_gain_and_the_bias_the_solution_reports(variant, p, tau):
    """Unichain and multichain (a stuck leg: classes of different gains), with and without
    failures: the policy's own chain has the solution's gain and bias in every state."""
    model = make(**{"n_pairs": 2, "zones": 3, **variant})
    solution = analysis.solve_average_reward(model, p_fail=p, tau=tau)
    gain, bias = gain_and_bias(*policy_chain(model, solution.policy, p))
    np.testing.assert_allclose(solution.gain, gain, atol=1e-6)
    np.testing.assert_allclose(solution.bias, bias, atol=1e-6)
    assert solution.p_fail == p and np.issubdtype(solution.ties.dtype, np.integer)
    assert solution.ties.shape == gain.shape and solution.ties.min() >= 1
    assert (solution.ties > 1).any() and solution.ties.max() <= model.n_joint_actions


@pytest.mark.parametrize("chunk", [None, 1])
def test_the_gain_is_the_best_the_variants_with_a_late_better_class_can_reach(chunk, monkeypatch):
    """The reference figures of those variants: 1.2 clicks per step from every state with 3 zones
    (every state reaches the best cycle when no action fails), 6/7 with 4; also when each sweep
    block holds one state (the equations are checked over every block)."""
    if chunk is not None:
        monkeypatch.setattr("hexapod_envs.analysis.optimal.SOLVE_CHUNK", chunk)
    for zones, best in ((3, 1.2), (4, 6 / 7)):
        solution = analysis.solve_average_reward(make(n_pairs=2, zones=zones), p_fail=0.0)
        np.testing.assert_allclose(solution.gain, best, atol=1e-9)
        assert solution.ties.shape == solution.policy.shape == (solution.model.n_states,)
        assert solution.ties.max() <= solution.model.n_joint_actions


def test_an_infinite_tolerance_stops_each_solve_at_its_second_sweep():
    """The stop compares two successive sweeps' increments: never after one, always after two."""
    model = make(n_pairs=2, zones=3, basis="goto")
    assert analysis.solve_average_reward(model, tol=math.inf, max_iter=2).iterations == 2
    with pytest.raises(RuntimeError, match="converge"):
        analysis.solve_average_reward(model, tol=math.inf, max_iter=1)


@pytest.mark.parametrize("tau", [0.0, 1.0, 1.5, -0.5])
def test_a_tau_outside_zero_one_is_refused(tau):
    with pytest.raises(ValueError, match=r"^tau: "):
        analysis.solve_average_reward(make(n_pairs=2, zones=3), tau=tau)


@pytest.mark.parametrize("horizon", [-1, 1.5, None])
def test_a_bad_horizon_is_refused(horizon):
    with pytest.raises(ValueError, match=r"^horizon: "):
        analysis.best_return(make(n_pairs=2, zones=3), "BCBC", horizon)


def test_the_best_return_is_nothing_in_no_steps_and_when_every_action_fails():
    model = make(zones=3)  # the optimum walks 60 clicks in 10 steps from BCBCBC
    assert analysis.best_return(model, "BCBCBC", 10) == pytest.approx(60.0)
    assert analysis.best_return(model, "BCBCBC", 0) == 0.0
    assert analysis.best_return(model, "BCBCBC", 10, p_fail=1.0) == 0.0  # standing still


def test_a_start_is_the_same_as_a_string_indices_or_a_state_and_picks_its_own_gain():
    model = make(zones=3, faults={"L2": "stuck"})  # the stuck leg's zone decides the gain
    solution = analysis.solve_average_reward(model)
    starts = ["ABCABC", "BCBCBC", "CACACA"]
    gains = [solution.gain_from(s) for s in starts]
    assert len(set(np.round(gains, 6))) > 1
    for start, gain in zip(starts, gains, strict=True):
        zones = model.parse_init(start)
        state = int(model.encode_state(zones))
        for s0 in (list(zones), tuple(zones), np.asarray(zones), state, np.int32(state)):
            assert solution.gain_from(s0) == gain
        assert analysis.optimal_gain(model, s0=start) == pytest.approx(gain)
        assert analysis.best_return(model, zones, 3) == analysis.best_return(model, start, 3)


@pytest.mark.parametrize(
    "s0", [[1, 2, 1, 2, 1, True], (1, 2, 1, 2, 1.0, 2), np.array([[1, 2, 1, 2, 1, 2]])]
)
def test_a_start_of_booleans_floats_or_another_shape_is_refused(s0):
    with pytest.raises(ValueError, match=r"^s0: "):
        analysis.best_return(make(zones=3), s0, 3)


def test_the_refusal_of_a_variant_too_large_states_its_entries():
    model = make(n_pairs=5, zones=4)
    entries = model.n_states * model.n_joint_actions
    assert f"= {entries} entries" in analysis.unsolvable_reason(model)


def test_solves_show_their_sweeps_on_bars_only_when_asked(capsys, monkeypatch):
    monkeypatch.setattr(tqdm, "monitor_interval", 0)  # no monitor thread left to a fork
    model = make(n_pairs=2, zones=3)
    analysis.solve_average_reward(model)
    analysis.best_return(model, "BCBC", 4)
    assert capsys.readouterr().err == ""
    analysis.solve_average_reward(model, tol=math.inf, progress_bar=True)
    err = capsys.readouterr().err
    assert "optimum: 4sweep" in err  # both solves' sweeps, two each (no total known)
    analysis.best_return(model, "BCBC", 4, progress_bar=True)
    err = capsys.readouterr().err
    assert "best return" in err and "4/4" in err and "sweep" in err


def test_tables_compiled_for_the_solver_show_a_bar_only_when_asked(capsys, monkeypatch):
    monkeypatch.setattr(tqdm, "monitor_interval", 0)
    quiet, shown = make(n_pairs=4, zones=3), make(n_pairs=4, zones=3)  # past the envs' tables
    assert not quiet.compilable
    reward = analysis.expected_reward(quiet)
    assert capsys.readouterr().err == ""
    assert analysis.best_return(shown, "BCBCBCBC", 10, progress_bar=True) == pytest.approx(95.0)
    err = capsys.readouterr().err
    assert "joint tables" in err and "best return" in err
    analysis.solve_average_reward(make(n_pairs=4, zones=3), tol=math.inf, progress_bar=True)
    assert "joint tables" in capsys.readouterr().err
    assert reward.shape == (quiet.n_states, quiet.n_joint_actions)
