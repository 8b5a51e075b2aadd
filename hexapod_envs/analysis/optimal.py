"""The physical limit: the optimal average clicks per step by dynamic programming.

The joint MDP is the compiled tables (``next_state``, ``clicks``, ``fallen`` over every joint state
and joint action); the reward is ``clicks - fall_clicks * fallen``. With ``p_fail`` each leg's
action fails independently (the leg takes ``stay_action[zone]``), so a joint action ``a`` becomes
the effective joint action ``b`` with probability ``prod_l k(z_l)[a_l, b_l]``. That kernel is a
product over legs, so the expectation over the ``2 ** n_legs`` failure masks is exact without
enumerating them (see :class:`_FailureKernel`).

Average reward is solved by value iteration on the aperiodicity transform ``P~ = tau P + (1-tau) I``
(Puterman 8.5.4). ``V_n - V_{n-1}`` then converges to ``tau`` times the gain of every state, also in
the multichain case (a stuck leg splits the state space into closed classes with different gains),
and ``V_n - n (V_n - V_{n-1})`` to a solution of the optimality equations.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import partial, reduce

import numpy as np

from hexapod_envs import validation as check
from hexapod_envs.model import HexapodModel

TIE_TOLERANCE = 1e-6
"""Action values closer than this (in clicks) are ties in policy extraction."""


@dataclass(frozen=True)
class OptimalSolution:
    """The solution of the average-reward joint MDP.

    Attributes:
        gain: ``[S]`` optimal average reward (clicks per step, fall penalty included) from each
            joint state.
        bias: ``[S]`` the optimal bias (``sum_t E[r_t - g]``, Cesaro) from each joint state.
        policy: ``[S]`` a bias-optimal deterministic joint policy (joint action per joint state).
        ties: ``[S]`` how many joint actions are equally good there (gain, then bias); the policy
            takes the lowest index among them.
        p_fail: the action failure probability it was solved for.
        iterations: value-iteration sweeps of the gain problem until convergence.
    """

    gain: np.ndarray
    bias: np.ndarray
    policy: np.ndarray
    ties: np.ndarray
    p_fail: float
    iterations: int


def _tables(model: HexapodModel):
    if not model.compilable:
        raise ValueError(
            f"analysis: this variant has {model.n_states} joint states x "
            f"{model.n_joint_actions} joint actions, too many to compile into joint tables; "
            "exact dynamic programming needs a smaller variant (fewer legs, zones or actions)"
        )
    return model.tables


def _p_fail(model: HexapodModel, p_fail: float | None) -> float:
    p = model.config.p_fail if p_fail is None else p_fail
    return check.number("p_fail", p, 0.0, 1.0)


class _FailureKernel:
    """The expectation over action failures, ``E[X[s, b]]`` for ``b ~ k(s, a)``, as ``[S, A]``.

    Leg ``l`` takes ``b_l = a_l`` with probability ``1 - p_fail`` and its zone's stay action
    otherwise. When the stay action is the same in every zone (the cyclic basis) the kernel does
    not depend on the state and is one ``[A, A]`` matrix (a Kronecker product over legs);
    otherwise it is applied one leg axis at a time.
    """

    def __init__(self, model: HexapodModel, p_fail: float) -> None:
        m = model.n_actions
        stay = np.eye(m)[model.stay_action]  # [Z, M]: one-hot of the zone's stay action
        per_zone = (1 - p_fail) * np.eye(m)[None] + p_fail * stay[:, None, :]  # [Z, a, b]
        self.active = p_fail > 0
        self.joint = None
        if np.all(model.stay_action == model.stay_action[0]):
            self.joint = reduce(np.kron, [per_zone[0]] * model.n_legs)  # [A, A]
        else:
            zones = model.decode_state(np.arange(model.n_states))  # [S, L]
            self.legs = per_zone[zones][:, :, None]  # [S, L, 1, a, b]
        self.n_states, self.n_actions, self.n_legs = model.n_states, m, model.n_legs

    def __call__(self, values: np.ndarray) -> np.ndarray:
        if not self.active:
            return values
        if self.joint is not None:
            return values @ self.joint.T
        x = values
        for leg in range(self.n_legs):  # [S, before, b, after] -> [S, before, a, after]
            shape = (self.n_states, self.n_actions**leg, self.n_actions, -1)
            x = np.matmul(self.legs[:, leg], x.reshape(shape))
        return x.reshape(values.shape)


def _reward(model: HexapodModel) -> np.ndarray:
    tables = _tables(model)
    return tables.clicks - model.fall_clicks * tables.fallen


def _expected(model: HexapodModel, p_fail: float):
    kernel = _FailureKernel(model, p_fail)
    next_state = _tables(model).next_state.astype(np.intp)
    return kernel(_reward(model)), next_state, kernel


def expected_reward(model: HexapodModel, p_fail: float | None = None) -> np.ndarray:
    """``[S, A]`` the expected reward of every joint state and joint action under ``p_fail``."""
    return _expected(model, _p_fail(model, p_fail))[0]


def _relative_value_iteration(reward, next_state, expect, tau, tol, max_iter):
    """Gain and relative values of ``max_a reward + P V`` (``-inf`` rewards: forbidden actions)."""
    value = np.zeros(len(reward))
    step = np.full(len(reward), np.inf)
    for iteration in range(1, max_iter + 1):
        backup = (reward + expect(value[next_state])).max(axis=1)
        new_step = tau * (backup - value)  # (1 - tau) V + tau backup - V
        value = value + new_step
        if np.max(np.abs(new_step - step)) < tol:
            return new_step / tau, value - iteration * new_step, iteration
        step = new_step
    raise RuntimeError(f"value iteration did not converge in {max_iter} sweeps")


def _best(q: np.ndarray, allowed: np.ndarray) -> np.ndarray:
    """The allowed actions whose value ties with the best allowed one."""
    q = np.where(allowed, q, -np.inf)
    return allowed & (q >= q.max(axis=1, keepdims=True) - TIE_TOLERANCE)


def solve_average_reward(
    model: HexapodModel,
    p_fail: float | None = None,
    *,
    tau: float = 0.5,
    tol: float = 1e-10,
    max_iter: int = 100_000,
) -> OptimalSolution:
    """The optimal gain, the optimal bias and a bias-optimal joint policy.

    Relative value iteration gives the gain ``g`` and a solution ``h`` of the optimality equations;
    many joint actions tie in them (lifting a tripod before or after the other strokes earns the
    same average). Ties are broken by bias optimality (Puterman 10.3): among the actions that
    conserve ``g`` and then ``h``, maximise the average of the state reward ``-h`` (a second,
    restricted relative value iteration), which prefers the policies that earn their clicks
    earlier; what still ties goes to the lowest joint action index.

    Args:
        model: a variant small enough to compile (a clear ``ValueError`` otherwise).
        p_fail: the action failure probability; the model's own by default.
        tau: the aperiodicity transform's weight on the real transition, in ``(0, 1)``.
        tol: stop when no state's per-step increment changes by more than this.
        max_iter: give up (``RuntimeError``) after this many sweeps.
    """
    p = _p_fail(model, p_fail)
    if not 0 < tau < 1:
        raise ValueError(f"tau: expected a number in (0, 1), got {tau!r}")
    reward, next_state, expect = _expected(model, p)
    solve = partial(
        _relative_value_iteration,
        next_state=next_state,
        expect=expect,
        tau=tau,
        tol=tol,
        max_iter=max_iter,
    )
    gain, h, iterations = solve(reward)
    allowed = _best(expect(gain[next_state]), np.ones(reward.shape, dtype=bool))
    allowed = _best(reward + expect(h[next_state]), allowed)
    # bias optimality: the bias of a policy conserving (g, h) is h - P* h, so maximise -P* h
    u, w, _ = solve(np.where(allowed, -h[:, None], -np.inf))
    allowed = _best(expect(u[next_state]), allowed)
    allowed = _best(expect(w[next_state]), allowed)
    return OptimalSolution(
        gain=gain,
        bias=h + u,
        policy=allowed.argmax(axis=1),
        ties=allowed.sum(axis=1),
        p_fail=p,
        iterations=iterations,
    )


def _initial_states(model: HexapodModel, s0) -> np.ndarray:
    """The start states meant by ``s0``: a zone string, zone indices or one joint state index;
    ``None`` means the model's ``init`` and ``"random"`` every joint state."""
    if s0 is None:
        zones = model.init
    elif isinstance(s0, (str, list, tuple)) or (isinstance(s0, np.ndarray) and s0.ndim == 1):
        zones = model.parse_init(s0 if isinstance(s0, str) else np.asarray(s0), option="s0")
    elif check.is_integer(s0) and 0 <= s0 < model.n_states:
        return np.array([s0], dtype=np.int64)
    else:
        raise ValueError(
            f"s0: expected a zone string, {model.n_legs} zone indices or a joint state in "
            f"[0, {model.n_states}), got {s0!r}"
        )
    if zones is None:
        return np.arange(model.n_states)
    return np.atleast_1d(model.encode_state(zones))


def optimal_gain(model: HexapodModel, p_fail: float | None = None, s0=None) -> float:
    """The best average clicks per step: from ``s0``, else averaged over the model's ``init``
    (its one initial state, or every joint state uniformly for ``init="random"``)."""
    states = _initial_states(model, s0)
    return float(solve_average_reward(model, p_fail).gain[states].mean())


def best_return(model: HexapodModel, s0, horizon: int, p_fail: float | None = None) -> float:
    """The best expected return (clicks, fall penalty included) of ``horizon`` steps from ``s0``,
    by finite-horizon dynamic programming (from ``"BCBCBC"``, 10 steps: 60 clicks)."""
    check.integer("horizon", horizon, 0)
    states = _initial_states(model, s0)
    reward, next_state, expect = _expected(model, _p_fail(model, p_fail))
    value = np.zeros(model.n_states)
    for _ in range(horizon):
        value = (reward + expect(value[next_state])).max(axis=1)
    return float(value[states].mean())
