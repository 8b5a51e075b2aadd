"""The physical limit: the best average clicks per step of a variant, by dynamic programming.

The joint MDP: a state is the joint zones, an action the joint action, the dynamics the joint
tables (:class:`~hexapod_envs.model.JointTables`: the model's step over every pair), the reward
``clicks - fall_clicks * fallen``. With ``p_fail`` each leg's action independently becomes its
zone's stay action; the expectation over the ``2 ** n_legs`` failure masks is exact, by the
factors of the failure kernel (a product over legs) rather than by enumerating the masks.

Size. The solver keeps the joint tables (3 bytes per (state, action) entry up to ``2 ** 16``
states, 5 beyond) and sweeps them ``SOLVE_CHUNK`` entries at a time, so that its memory is the
tables' plus a bool per entry (the policy's ties). It takes variants of up to
``MAX_SOLVER_ENTRIES`` entries (:func:`solvable`): every variant of up to 4 pairs with the cyclic
basis, 4 pairs with 3 zones and the goto basis, and, the largest, 5 pairs with 3 zones (59049
states x 1024 joint actions); larger ones get a ``ValueError`` that says so (its time and
memory, measured: docs/design.md §3).

Average reward is solved by relative value iteration on the aperiodicity transform
``P~ = tau P + (1 - tau) I`` (Puterman 8.5.4): ``V_n - V_{n-1}`` converges to ``tau`` times the
gain of every state, also when the chain is multichain (a stuck leg splits the states into closed
classes of different gains), and ``V_n - n (V_n - V_{n-1})`` to a solution of the optimality
equations. The increments can stand still for many sweeps before a state finds its path to a
class of higher gain, so a solve ends only where its gain and values solve those equations.
"""

from __future__ import annotations

import weakref
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import partial, reduce

import numpy as np

from hexapod_envs import validation as check
from hexapod_envs.model import HexapodModel, JointTables

MAX_SOLVER_ENTRIES = 1 << 26
"""The most (joint state, joint action) entries the exact solver takes (at most 400 MB)."""
SOLVE_CHUNK = 1 << 16
"""(state, action) entries swept at once: bounds the solver's working memory."""
TIE_TOLERANCE = 1e-6
"""Action values closer than this (in clicks) are ties in policy extraction."""

_COMPILED: weakref.WeakKeyDictionary[HexapodModel, JointTables] = weakref.WeakKeyDictionary()
"""Joint tables compiled for the solver, kept while their model lives (the model caches its own
tables only up to the environments' limit)."""


def solvable(model: HexapodModel) -> bool:
    """Whether the exact solver takes ``model`` (at most ``MAX_SOLVER_ENTRIES`` entries)."""
    return model.n_states * model.n_joint_actions <= MAX_SOLVER_ENTRIES


def unsolvable_reason(model: HexapodModel) -> str:
    """Why the exact solver refuses ``model`` (for messages wherever an optimum is missing)."""
    return (
        f"no exact optimum: this variant has {model.n_states} joint states x "
        f"{model.n_joint_actions} joint actions = {model.n_states * model.n_joint_actions} "
        f"entries, more than the {MAX_SOLVER_ENTRIES} the exact solver takes (the largest variant "
        "it solves has 5 pairs, 3 zones and the cyclic basis; take fewer legs, zones or basis "
        "behaviours)"
    )


def _joint_tables(model: HexapodModel, progress_bar: bool) -> JointTables:
    if model.compilable:
        return model.tables
    if not solvable(model):
        raise ValueError(f"analysis: {unsolvable_reason(model)}")
    if model not in _COMPILED:
        _COMPILED[model] = JointTables.compile(model, progress_bar)
    return _COMPILED[model]


class _Sweeps:
    """Counts the sweeps of a solve, on a tqdm bar when asked (``total`` when known)."""

    def __init__(self, progress_bar: bool, desc: str, total: int | None = None) -> None:
        self.bar = None
        if progress_bar:
            from tqdm.auto import tqdm

            self.bar = tqdm(total=total, desc=desc, unit="sweep")

    def __call__(self) -> None:
        if self.bar is not None:
            self.bar.update()

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def _p_fail(model: HexapodModel, p_fail: float | None) -> float:
    p = model.config.p_fail if p_fail is None else p_fail
    return check.number("p_fail", p, 0.0, 1.0)


def failure_kernel(model: HexapodModel, p_fail: float) -> np.ndarray:
    """Return ``[Z, a, b]``: the probability that a leg in zone ``z`` given the action ``a`` takes
    the action ``b``, when its action fails (the leg takes its zone's stay action) with probability
    ``p_fail``. A joint action's is the product of its legs'."""
    eye = np.eye(model.n_actions)
    return (1 - p_fail) * eye[None] + p_fail * eye[model.stay_action][:, None, :]


class _FailureKernel:
    """``E[X[s, b]]`` over the action failures, ``b ~ k(s, a)``, for a block of states.

    Leg ``l`` keeps its action ``a_l`` with probability ``1 - p_fail`` and takes its zone's stay
    action otherwise, so the kernel is a Kronecker product over legs. Where the stay action is the
    same in every zone (the cyclic basis) it does not depend on the state: two matrix products, by
    the Kronecker factors of the front and the back half of the legs. Otherwise a pass per leg
    averages the joint-action axis over that leg, by each state's own stay action.
    """

    def __init__(self, model: HexapodModel, p_fail: float) -> None:
        self.p = p_fail
        self.n_actions = model.n_actions
        self.n_legs = n_legs = model.n_legs
        stay = model.stay_action
        self.factors = self.stay = None
        if p_fail == 0:
            return
        if np.all(stay == stay[0]):
            leg = failure_kernel(model, p_fail)[0]  # [a, b]: P(b | a), in every zone
            front = n_legs // 2
            self.factors = (
                reduce(np.kron, [leg] * front),
                reduce(np.kron, [leg] * (n_legs - front)).T,
            )
        else:
            self.stay = stay[model.decode_state(np.arange(model.n_states))].astype(np.intp)

    def __call__(self, x: np.ndarray, block: slice) -> np.ndarray:
        """``x [rows, A]`` (the block's states; it may be overwritten) averaged over failures."""
        if self.p == 0:
            return x
        if self.factors is not None:
            front, back = self.factors
            return np.matmul(front, x.reshape(len(x), len(front), -1) @ back).reshape(x.shape)
        m, p = self.n_actions, self.p
        rows = np.arange(len(x))
        for leg in range(self.n_legs):  # [rows, before, a_leg, after]
            x4 = x.reshape(len(x), m**leg, m, -1)
            failed = p * x4[rows, :, self.stay[block, leg]][:, :, None]
            x4 *= 1 - p
            x4 += failed
        return x


class _JointMDP:
    """The joint MDP of a model under ``p_fail``, swept a block of joint states at a time."""

    def __init__(self, model: HexapodModel, p_fail: float, progress_bar: bool = False) -> None:
        tables = _joint_tables(model, progress_bar)
        self.next_state = tables.next_state
        self.outcome = tables.outcome
        self.reward_of = tables.outcome_clicks - model.fall_clicks * tables.outcome_fallen
        self.n_states, self.n_actions = model.n_states, model.n_joint_actions
        rows = max(1, SOLVE_CHUNK // self.n_actions)
        self.blocks = [
            slice(first, min(first + rows, self.n_states))
            for first in range(0, self.n_states, rows)
        ]
        self.kernel = _FailureKernel(model, p_fail)

    def expected(self, block: slice, value: np.ndarray, rewarded: bool = True) -> np.ndarray:
        """Return ``[rows, A]``: the expected reward (if ``rewarded``) plus ``value`` of the next
        state, of every joint action in the block's states."""
        x = value[self.next_state[block]]
        if rewarded:
            x += self.reward_of[self.outcome[block]]
        return self.kernel(x, block)

    def backup(self, value: np.ndarray) -> np.ndarray:
        """Return ``[S]``: ``max_a E[reward + value[next]]`` (one sweep)."""
        return np.concatenate([self.expected(b, value).max(axis=1) for b in self.blocks])


def expected_reward(model: HexapodModel, p_fail: float | None = None) -> np.ndarray:
    """Return ``[S, A]`` the expected reward of every joint state and joint action under
    ``p_fail``."""
    mdp = _JointMDP(model, _p_fail(model, p_fail))
    zero = np.zeros(model.n_states)
    return np.concatenate([mdp.expected(b, zero) for b in mdp.blocks])


class _Restricted:
    """The bias problem of a solution ``(g, h)`` of ``mdp``: the actions ``allowed`` (those that
    conserve ``g`` and then ``h``), the state reward ``-h``, the same transitions."""

    def __init__(self, mdp: _JointMDP, allowed: np.ndarray, h: np.ndarray) -> None:
        self.mdp, self.allowed, self.h = mdp, allowed, h
        self.n_states, self.n_actions, self.blocks = mdp.n_states, mdp.n_actions, mdp.blocks

    def expected(self, block: slice, value: np.ndarray, rewarded: bool = True) -> np.ndarray:
        """Return ``[rows, A]``: as :meth:`_JointMDP.expected`, ``-inf`` where not allowed."""
        x = self.mdp.expected(block, value, rewarded=False)
        if rewarded:
            x -= self.h[block, None]
        return np.where(self.allowed[block], x, -np.inf)

    def backup(self, value: np.ndarray) -> np.ndarray:
        """Return ``[S]``: ``max_a E[reward + value[next]]`` over the allowed actions."""
        return np.concatenate([self.expected(b, value).max(axis=1) for b in self.blocks])


_Problem = _JointMDP | _Restricted


def _conserving(problem: _Problem, g: np.ndarray, h: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Return ``[S, A]`` the actions that conserve ``g`` and then ``h`` (ties within
    ``TIE_TOLERANCE``), and ``[S]`` how far each state is from solving the multichain optimality
    equations ``g = max_a P_a g`` and ``g + h = max_{a conserving g} r_a + P_a h`` (Puterman
    9.1): the larger violation of the two. Only the optimal gain solves them."""
    conserving = np.empty((problem.n_states, problem.n_actions), dtype=bool)
    violation = np.zeros(problem.n_states)
    for b in problem.blocks:
        next_gain = problem.expected(b, g, rewarded=False)
        value = np.where(_best(next_gain), problem.expected(b, h), -np.inf)
        conserving[b] = _best(value)
        violation[b] = np.maximum(
            np.abs(next_gain.max(axis=1) - g[b]), np.abs(value.max(axis=1) - g[b] - h[b])
        )
    return conserving, violation


def _relative_value_iteration(
    problem: _Problem, tau: float, tol: float, max_iter: int, swept: Callable[[], None]
) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
    """Return the gain, relative values, conserving actions (see :func:`_conserving`) and sweeps
    of an average-reward ``problem``; ``swept()`` after each sweep.

    It stops at the first sweep after which no state's per-step increment changed by more than
    ``tol`` and the gain and values it implies solve the optimality equations within ``max(tol,
    TIE_TOLERANCE)``. Increments alone can stand still for many sweeps while a state's best path
    to a class of higher gain is still being found (a multichain problem), so the equations are
    checked at every such sweep.
    """
    value = np.zeros(problem.n_states)
    step = np.full(problem.n_states, np.inf)
    for iteration in range(1, max_iter + 1):
        new_step = tau * (problem.backup(value) - value)  # (1 - tau) V + tau backup - V
        swept()
        value = value + new_step
        if np.max(np.abs(new_step - step)) < tol:
            gain, h = new_step / tau, value - iteration * new_step
            conserving, violation = _conserving(problem, gain, h)
            if violation.max() <= max(tol, TIE_TOLERANCE):
                return gain, h, conserving, iteration
        step = new_step
    raise RuntimeError(f"value iteration did not converge in {max_iter} sweeps")


def _best(q: np.ndarray) -> np.ndarray:
    """The actions whose value ``q [rows, A]`` ties with the best (``-inf``: not an action)."""
    return q >= q.max(axis=1, keepdims=True) - TIE_TOLERANCE


@dataclass(frozen=True)
class OptimalSolution:
    """The solution of the average-reward joint MDP of ``model``.

    Attributes:
        gain: ``[S]`` optimal average reward (clicks per step, fall penalty included) from each
            joint state; :meth:`gain_from` gives it for a start, :attr:`max_gain` over all.
        bias: ``[S]`` the optimal bias (``sum_t E[r_t - g]``, Cesaro) from each joint state.
        policy: ``[S]`` a bias-optimal deterministic joint policy (joint action per joint state).
        ties: ``[S]`` how many joint actions are equally good there (gain, then bias); the policy
            takes the lowest index among them.
        p_fail: the action failure probability it was solved for.
        iterations: value-iteration sweeps of the gain problem until convergence.
        model: the model solved.
    """

    gain: np.ndarray
    bias: np.ndarray
    policy: np.ndarray
    ties: np.ndarray
    p_fail: float
    iterations: int
    model: HexapodModel = field(repr=False, compare=False)

    def gain_from(self, s0=None) -> float:
        """Return the optimal average clicks per step from ``s0``: a zone string (``"BCBCBC"``),
        zone indices or a joint state index; ``"random"`` averages over every joint state uniformly;
        None means the model's ``init``."""
        return float(self.gain[_initial_states(self.model, s0)].mean())

    @property
    def max_gain(self) -> float:
        """The best optimal average clicks per step over every start."""
        return float(self.gain.max())


def solve_average_reward(
    model: HexapodModel,
    p_fail: float | None = None,
    *,
    tau: float = 0.5,
    tol: float = 1e-10,
    max_iter: int = 100_000,
    progress_bar: bool = False,
) -> OptimalSolution:
    """Return the optimal gain, the optimal bias and a bias-optimal joint policy.

    Relative value iteration gives the gain ``g`` and a solution ``h`` of the optimality equations.
    Among the actions that conserve ``g`` and then ``h`` (many tie: lifting a tripod before or
    after the other strokes earns the same average), bias optimality (Puterman 10.3) keeps those
    that maximise the average of the state reward ``-h`` (a second, restricted relative value
    iteration): the policies that earn their clicks earlier. The lowest joint action index breaks
    what still ties.

    Args:
        model: a variant of at most ``MAX_SOLVER_ENTRIES`` (state, action) entries (a
            ``ValueError`` saying so otherwise).
        p_fail: the action failure probability; the model's own by default.
        tau: the aperiodicity transform's weight on the real transition, in ``(0, 1)``.
        tol: stop when no state's per-step increment changes by more than this in a sweep and
            the gain and values solve the optimality equations within ``max(tol,
            TIE_TOLERANCE)``.
        max_iter: give up (``RuntimeError``) after this many sweeps.
        progress_bar: show the compilation of the tables (where the model has none) and the
            sweeps on tqdm bars.
    """
    p = _p_fail(model, p_fail)
    if not 0 < tau < 1:
        raise ValueError(f"tau: expected a number in (0, 1), got {tau!r}")
    mdp = _JointMDP(model, p, progress_bar)
    swept = _Sweeps(progress_bar, "optimum")
    solve = partial(_relative_value_iteration, tau=tau, tol=tol, max_iter=max_iter, swept=swept)
    gain, h, conserving, iterations = solve(mdp)
    # bias optimality: the bias of a policy conserving (g, h) is h - P* h, so maximise -P* h
    u, _, best, _ = solve(_Restricted(mdp, conserving, h))
    policy, ties = best.argmax(axis=1), best.sum(axis=1)
    swept.close()
    return OptimalSolution(gain, h + u, policy, ties, p, iterations, model)


def _initial_states(model: HexapodModel, s0) -> np.ndarray:
    """The start states meant by ``s0``: a zone string, zone indices or one joint state index;
    ``None`` means the model's ``init`` and ``"random"`` every joint state."""
    if s0 is None:
        zones = model.init
    elif isinstance(s0, (str, list, tuple)) or (isinstance(s0, np.ndarray) and s0.ndim == 1):
        zones = model.parse_init(s0, option="s0")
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
    """Return the best average clicks per step: from ``s0``, else averaged over the model's ``init``
    (its one initial state, or every joint state uniformly for ``init="random"``)."""
    states = _initial_states(model, s0)  # checked before the solve
    return float(solve_average_reward(model, p_fail).gain[states].mean())


def best_return(
    model: HexapodModel,
    s0,
    horizon: int,
    p_fail: float | None = None,
    *,
    progress_bar: bool = False,
) -> float:
    """Return the best expected return (clicks, fall penalty included) of ``horizon`` steps from
    ``s0`` (as :meth:`OptimalSolution.gain_from` reads it), by finite-horizon dynamic programming
    (from ``"BCBCBC"``, 10 steps: 60 clicks); ``progress_bar`` as :func:`solve_average_reward`'s."""
    check.integer("horizon", horizon, 0)
    states = _initial_states(model, s0)
    mdp = _JointMDP(model, _p_fail(model, p_fail), progress_bar)
    swept = _Sweeps(progress_bar, "best return", horizon)
    value = np.zeros(model.n_states)
    for _ in range(horizon):
        value = mdp.backup(value)
        swept()
    swept.close()
    return float(value[states].mean())
