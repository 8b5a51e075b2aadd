"""Exact scores of lookup-table controllers on a hexapod variant, many controllers at once.

Every learner of the reproduction is scored by its greedy controller (a lookup table per leg or
role), with no sampling, against the DP optimum of the same variant (:mod:`hexapod_envs.analysis`):

- ``greedy_return``: the return of one episode (the variant's episode length, from its start, the
  fall penalty included); with action failures, its expectation. ``optimal_return`` is the best
  expected return of that episode, ``return_ratio`` their ratio.
- ``speed``: the clicks walked per step over the first ``steps`` steps from the start (a long
  run); ``reward_rate`` the same less the fall penalties, ``fall_rate`` the falls per step; with
  action failures, their expectations. ``optimal_gain`` is the best long-run reward per step,
  ``speed_ratio`` is ``reward_rate / optimal_gain``.
- ``standstill``: the fraction of the long run spent standing still for good, in joint states
  where the controller keeps every leg where it is (a leg that stays cannot fail, so nothing
  moves the robot on).

These are the expectations of what the sweep's sampled rollouts measure
(:func:`benchmarks.sweep.runner.evaluate`). A random start (``init="random"``) averages over every
joint state. Under a controller the joint state is a Markov chain (deterministic without action
failures): its distribution is propagated step by step from the start, over the few effective
joint actions each state's action can become, and what each state earns is weighted by the
expected number of steps spent there.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from agents.controller import LookupTableController
from hexapod_envs import analysis
from hexapod_envs.model import HexapodModel

METRICS = (
    "greedy_return",
    "optimal_return",
    "return_ratio",
    "speed",
    "reward_rate",
    "fall_rate",
    "optimal_gain",
    "speed_ratio",
    "standstill",
)
LONG_RUN = ("speed", "reward_rate", "fall_rate", "standstill")

_OPTIMA: dict[tuple[str, int], tuple[float, float]] = {}


def optimum(model: HexapodModel, horizon: int) -> tuple[float, float]:
    """Return ``(optimal_return, optimal_gain)`` of the variant: the best expected return of an
    episode of ``horizon`` steps from its start, and the best long-run reward per step (cached per
    configuration)."""
    key = (repr(model.config), horizon)
    if key not in _OPTIMA:
        _OPTIMA[key] = (analysis.best_return(model, None, horizon), analysis.optimal_gain(model))
    return _OPTIMA[key]


def _starts(model: HexapodModel) -> np.ndarray:
    """The start distribution over the joint states: the model's ``init``, or uniform."""
    start = np.zeros(model.n_states)
    if model.init is None:
        start[:] = 1.0 / model.n_states
    else:
        start[model.encode_state(model.init)] = 1.0
    return start


def policies(model: HexapodModel, controllers: Sequence[LookupTableController]) -> np.ndarray:
    """Return ``[N, S]``: each controller's joint action in every joint state."""
    for controller in controllers:
        controller.check_model(model)
    per_controller = [c.leg_tables() for c in controllers]
    legs = [np.stack([tables[leg] for tables in per_controller]) for leg in range(model.n_legs)]
    return analysis.joint_policy_from_tables(model, legs)


def score(
    model: HexapodModel,
    controllers: Sequence[LookupTableController],
    horizon: int,
    steps: int,
) -> list[dict[str, float]]:
    """Return the metrics of each controller on ``model`` (see the module docstring), in order:
    episodes of ``horizon`` steps, long runs of ``steps``."""
    if not controllers:
        return []
    values = _propagated(model, policies(model, controllers), _starts(model), horizon, steps)
    return with_optima(model, horizon, values)


def with_optima(
    model: HexapodModel, horizon: int, values: dict[str, np.ndarray]
) -> list[dict[str, float]]:
    """Return every metric of each of ``N`` controllers: their measured ``values``
    (``greedy_return`` and :data:`LONG_RUN`, ``[N]`` each) with the variant's optima and the ratios
    to them."""
    n = len(values["greedy_return"])
    best, gain = optimum(model, horizon)
    values = {
        **values,
        "optimal_return": np.full(n, best),
        "optimal_gain": np.full(n, gain),
        "return_ratio": values["greedy_return"] / best,
        "speed_ratio": values["reward_rate"] / gain,
    }
    return [{m: float(values[m][i]) for m in METRICS} for i in range(n)]


def effective_actions(model: HexapodModel, policy: np.ndarray) -> np.ndarray:
    """Return ``[N, S, A]``: the probability that the joint action ``policy [N, S]`` taken in each
    joint state becomes each effective joint action when every leg's action fails (the leg takes its
    zone's stay action) independently with probability ``p_fail``."""
    per_zone = analysis.failure_kernel(model, model.config.p_fail)  # [Z, a, b]
    zones = model.decode_state(np.arange(model.n_states))  # [S, L]
    wanted = model.decode_action(policy)  # [N, S, L]
    effective = model.decode_action(np.arange(model.n_joint_actions))  # [A, L]
    prob = np.ones((*policy.shape, model.n_joint_actions))
    for leg in range(model.n_legs):
        rows = per_zone[zones[:, leg], wanted[..., leg]]  # [N, S, b]
        prob *= rows[..., effective[:, leg]]
    return prob


def _propagated(
    model: HexapodModel, policy: np.ndarray, start: np.ndarray, horizon: int, steps: int
) -> dict[str, np.ndarray]:
    """The expected metrics of the joint policies ``policy [N, S]``: the state distributions of
    all of them propagated together over the (controller, state, effective action) triples of
    non-zero probability."""
    tables, n, n_states = model.tables, len(policy), model.n_states
    prob = effective_actions(model, policy)  # [N, S, A]
    controller, state, action = np.nonzero(prob)
    weight = prob[controller, state, action]
    source = controller * n_states + state
    target = controller * n_states + tables.next_state[state, action].astype(np.int64)
    clicks, fallen = tables.clicks[state, action], tables.fallen[state, action]
    per_state = {  # the expectation of what each (controller, state) earns in a step: [N * S]
        name: np.bincount(source, weights=weight * value, minlength=n * n_states)
        for name, value in (
            ("speed", clicks),
            ("reward_rate", clicks - model.fall_clicks * fallen),
            ("fall_rate", fallen.astype(np.float64)),
        )
    }
    moving = np.bincount(source, weights=weight * (target != source), minlength=n * n_states)
    per_state["standstill"] = (moving == 0).astype(np.float64)
    distribution = np.tile(start, n)  # [N * S]
    visits = np.zeros(n * n_states)  # expected steps spent in each state, over the first T
    episode = np.zeros(n * n_states)  # the same over the first horizon steps
    for step in range(max(horizon, steps)):
        if step < steps:
            visits += distribution
        if step < horizon:
            episode += distribution
        distribution = np.bincount(
            target, weights=distribution[source] * weight, minlength=n * n_states
        )
    out = {name: _total(visits * per_state[name], n) / steps for name in LONG_RUN}
    out["greedy_return"] = _total(episode * per_state["reward_rate"], n)
    return out


def _total(values: np.ndarray, n: int) -> np.ndarray:
    """``[n]``: the sums over each controller's states of ``values [n * S]``."""
    return values.reshape(n, -1).sum(axis=1)
