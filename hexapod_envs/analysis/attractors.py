"""Attractors of deterministic controllers: the joint-state map as a functional graph.

A deterministic joint policy (a cellular-automaton controller) turns the model into a map
``next_state[s]`` over the ``S`` joint states. Every start state runs into exactly one limit cycle;
its basin is the set of states that do. Everything here works on arrays ``[..., S]`` with leading
batch dimensions (a population of controllers), with gathers only: pointer doubling reaches the
limit cycle of every start in ``ceil(log2 S)`` rounds, with no Python loop over states.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from hexapod_envs import validation as check
from hexapod_envs.model import HexapodModel
from hexapod_envs.validation import is_index_array


def map_array(next_state: np.ndarray, option: str = "next_state") -> np.ndarray:
    """Check a joint transition map and return it as intp (the analyses' one input check).

    Args:
        next_state: ``[..., S]`` integers, each joint state's successor, within ``[0, S)``.
        option: the name the error gives the array.

    Returns:
        ``next_state`` as an intp array (not copied when it is one already).

    Raises:
        ValueError: naming ``option``, when it is not a non-empty integer array or a successor
            lies outside ``[0, S)``.
    """
    f = np.asarray(next_state)
    if f.ndim < 1 or f.shape[-1] == 0 or not np.issubdtype(f.dtype, np.integer):
        raise ValueError(
            f"{option}: expected a non-empty integer array [..., S] of joint states, "
            f"got {f.dtype} array of shape {f.shape}"
        )
    n_states = f.shape[-1]
    if f.min() < 0 or f.max() >= n_states:
        raise ValueError(
            f"{option}: joint states must lie in [0, {n_states}), got {f.min()}..{f.max()}"
        )
    return f.astype(np.intp, copy=False)


def _compose(g: np.ndarray, f: np.ndarray) -> np.ndarray:
    """``g o f`` for maps ``[..., S]`` (``g[f[s]]`` batch-wise)."""
    return np.take_along_axis(g, f, axis=-1)


def successors(model: HexapodModel, joint_action: np.ndarray) -> np.ndarray:
    """Return the joint-state map of a deterministic joint policy.

    Args:
        model: the robot.
        joint_action: ``[..., S]`` int, the joint action index taken in every joint state.

    Returns:
        ``[..., S]`` the next joint state of every joint state. Through the compiled tables when
        the model compiles, else through :meth:`HexapodModel.step` on the decoded states.
    """
    a = _joint_actions(model, joint_action)
    states = np.arange(model.n_states)
    if model.compilable:
        return model.tables.next_state[states, a].astype(np.intp)
    return _stepped(model, a)[0]


def policy_step(
    model: HexapodModel, joint_action: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Return every joint state's step under a deterministic joint policy ``[..., S]``.

    Returns:
        ``next_state``, ``clicks`` (distance walked, no fall penalty) and ``fallen``, each
        ``[..., S]``: what :meth:`HexapodModel.step` gives for the state and its joint action.
    """
    a = _joint_actions(model, joint_action)
    if not model.compilable:
        return _stepped(model, a)
    tables, states = model.tables, np.arange(model.n_states)
    outcome = tables.outcome[states, a]
    next_state = tables.next_state[states, a].astype(np.intp)
    return next_state, tables.outcome_clicks[outcome], tables.outcome_fallen[outcome]


def _joint_actions(model: HexapodModel, joint_action: np.ndarray) -> np.ndarray:
    a = np.asarray(joint_action)
    if a.ndim < 1 or a.shape[-1] != model.n_states or not np.issubdtype(a.dtype, np.integer):
        raise ValueError(
            f"joint_action: expected an integer array [..., {model.n_states}] (one joint action "
            f"per joint state), got {a.dtype} array of shape {a.shape}"
        )
    if a.size and (a.min() < 0 or a.max() >= model.n_joint_actions):
        raise ValueError(f"joint_action: joint actions must lie in [0, {model.n_joint_actions})")
    return a


def _stepped(model: HexapodModel, a: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`policy_step` through :meth:`HexapodModel.step` (variants too large to compile)."""
    zones = np.broadcast_to(model.decode_state(np.arange(model.n_states)), (*a.shape, model.n_legs))
    actions = model.decode_action(a)
    next_zones, strokes, fallen = model.step(
        zones.reshape(-1, model.n_legs), actions.reshape(-1, model.n_legs)
    )
    next_state = model.encode_state(next_zones).reshape(a.shape).astype(np.intp)
    return next_state, model.clicks(strokes).reshape(a.shape), fallen.reshape(a.shape)


def joint_policy_from_tables(model: HexapodModel, leg_tables: Sequence[np.ndarray]) -> np.ndarray:
    """Return the joint policy of one lookup table per leg (a CA controller), ``[..., S]``.

    Args:
        model: the robot.
        leg_tables: one int array ``[..., n_zones ** K_leg]`` per leg, in agent order: the leg's
            action for each of its index observations (:meth:`HexapodModel.observe_index`).
            Leading dimensions (a population) must broadcast together.
    """
    if len(leg_tables) != model.n_legs:
        raise ValueError(
            f"leg_tables: expected {model.n_legs} tables (one per leg), got {len(leg_tables)}"
        )
    sizes = model.n_zones**model.obs_sizes
    tables = [np.asarray(t) for t in leg_tables]
    for name, table, size in zip(model.morphology.names, tables, sizes, strict=True):
        if table.ndim < 1 or table.shape[-1] != size or not np.issubdtype(table.dtype, np.integer):
            raise ValueError(
                f"leg_tables[{name}]: expected an integer array [..., {size}], "
                f"got {table.dtype} array of shape {table.shape}"
            )
        if table.size and (table.min() < 0 or table.max() >= model.n_actions):
            raise ValueError(f"leg_tables[{name}]: actions must lie in [0, {model.n_actions})")
    batch = np.broadcast_shapes(*(t.shape[:-1] for t in tables))
    flat = np.concatenate([np.broadcast_to(t, (*batch, t.shape[-1])) for t in tables], axis=-1)
    offsets = np.concatenate([[0], np.cumsum(sizes)[:-1]])
    obs = model.observe_index(model.decode_state(np.arange(model.n_states)))  # [S, L]
    actions = flat[..., offsets + obs]  # [..., S, L]
    return model.encode_action(actions)


def settle(next_state: np.ndarray, steps: int | None = None) -> np.ndarray:
    """Where every start state is after ``steps`` steps of the map, ``[..., S]``.

    By binary powering (pointer doubling). The default, the power of two at or above ``S``, is at
    least ``S`` steps: every result then lies on the limit cycle of its start.
    """
    f = map_array(next_state)
    n_states = f.shape[-1]
    if steps is None:
        steps = 1 << max(n_states - 1, 1).bit_length()
    check.integer("steps", steps, 0)
    result = np.broadcast_to(np.arange(n_states), f.shape)
    power = f
    while steps:
        if steps & 1:
            result = _compose(power, result)
        steps >>= 1
        if steps:
            power = _compose(power, power)
    return np.array(result)


def _orbit_minimum(f: np.ndarray) -> np.ndarray:
    """``[..., S]``: the smallest state on each state's forward orbit over at least ``S`` steps,
    which for a state on a limit cycle is the smallest state of its cycle."""
    low, jump = np.broadcast_to(np.arange(f.shape[-1]), f.shape), f
    for _ in range(max(f.shape[-1] - 1, 1).bit_length()):
        low = np.minimum(low, _compose(low, jump))
        jump = _compose(jump, jump)
    return low


def cycle_means(next_state: np.ndarray, values: np.ndarray) -> np.ndarray:
    """Return ``[..., S]``: for every start state, the mean of ``values`` over the limit cycle it
    runs into: the long-run average per step of a quantity earned in each state (e.g. the clicks of
    each state's step under a controller), exactly.

    Args:
        next_state: ``[..., S]`` maps (a batch of controllers' joint-state maps).
        values: ``[..., S]`` the quantity of each state, broadcasting against ``next_state``.
    """
    f = map_array(next_state)
    v = np.broadcast_to(np.asarray(values, dtype=np.float64), f.shape).reshape(-1, f.shape[-1])
    n_maps, n_states = v.shape
    flat = f.reshape(n_maps, n_states)
    settled = settle(flat)
    offset = n_states * np.arange(n_maps)[:, None]
    on_cycle = np.zeros(n_maps * n_states, dtype=bool)
    on_cycle[(settled + offset).ravel()] = True
    key = (_orbit_minimum(flat) + offset).ravel()  # each cycle state's cycle, by its minimum
    sums = np.bincount(key[on_cycle], weights=v.ravel()[on_cycle], minlength=on_cycle.size)
    counts = np.bincount(key[on_cycle], minlength=on_cycle.size)
    cycle = key[(settled + offset).ravel()]
    return (sums[cycle] / counts[cycle]).reshape(f.shape)


def _on_cycle(f: np.ndarray, settled: np.ndarray) -> np.ndarray:
    """``[S]`` bool: the state lies on a limit cycle (it is the settled state of some start)."""
    mask = np.zeros(f.shape[-1], dtype=bool)
    mask[settled] = True
    return mask


def limit_cycles(next_state: np.ndarray) -> tuple[np.ndarray, list[np.ndarray]]:
    """Return every limit cycle of one map ``[S]`` and the cycle each start state runs into.

    Returns:
        ``cycle_id [S]`` (an index into ``cycles``) and ``cycles``: each limit cycle as its joint
        states in the map's order, starting from its smallest state; cycles are sorted by that
        smallest state.
    """
    f = map_array(next_state)
    if f.ndim != 1:
        raise ValueError(f"next_state: expected one map [S], got shape {f.shape}")
    settled = settle(f)
    rep = _orbit_minimum(f)[settled]
    heads, cycle_id = np.unique(rep, return_inverse=True)
    on_cycle = _on_cycle(f, settled)
    periods = np.bincount(rep[on_cycle], minlength=f.size)[heads]
    walk = [heads]  # walk all cycles at once, one step per row, up to the longest period
    for _ in range(int(periods.max()) - 1):
        walk.append(f[walk[-1]])
    walk = np.stack(walk)
    cycles = [walk[:p, c].astype(np.int64) for c, p in enumerate(periods)]
    return cycle_id.astype(np.int64), cycles


def basin_sizes(next_state: np.ndarray) -> np.ndarray:
    """Return ``[n_cycles]``: how many start states run into each cycle of :func:`limit_cycles`."""
    cycle_id, cycles = limit_cycles(next_state)
    return np.bincount(cycle_id, minlength=len(cycles))


def _target(target_states, n_states: int) -> np.ndarray:
    target = np.asarray(target_states)
    if (
        target.ndim != 1
        or target.size == 0
        or not is_index_array(target, n_states)
        or np.unique(target).size != target.size
    ):
        raise ValueError(
            f"target_states: expected a non-empty cycle of distinct joint states in "
            f"[0, {n_states}), got {target_states!r}"
        )
    return target.astype(np.intp)


def is_cycle(next_state: np.ndarray, target_states) -> np.ndarray:
    """Return ``[...]`` bool: the map steps through ``target_states`` in order, back to the
    first."""
    f = map_array(next_state)
    return _steps_through(f, _target(target_states, f.shape[-1]))


def _steps_through(f: np.ndarray, target: np.ndarray) -> np.ndarray:
    return np.all(f[..., target] == np.roll(target, -1), axis=-1)


def reach_fraction(next_state: np.ndarray, target_states) -> np.ndarray:
    """Return ``[...]``: the fraction of all start states whose limit cycle is the target cycle.

    ``target_states`` is an ordered cycle of joint states (e.g. the tripod); a map that does not
    step through it in that order scores 0. This is the GA's fitness.
    """
    f = map_array(next_state)
    target = _target(target_states, f.shape[-1])
    in_target = np.zeros(f.shape[-1], dtype=bool)
    in_target[target] = True
    reached = in_target[settle(f)].mean(axis=-1)
    return np.where(_steps_through(f, target), reached, 0.0)


def trajectory(next_state: np.ndarray, s0, steps: int) -> np.ndarray:
    """Return ``[..., steps + 1]``: the joint states from ``s0`` (``[...]``, one start per map)
    on."""
    f = map_array(next_state)
    check.integer("steps", steps, 0)
    start = np.asarray(s0)
    if (
        not np.issubdtype(start.dtype, np.integer)
        or start.size == 0
        or start.min() < 0
        or start.max() >= f.shape[-1]
    ):
        raise ValueError(f"s0: expected joint states in [0, {f.shape[-1]}), got {s0!r}")
    current = np.broadcast_to(start, f.shape[:-1]).astype(np.intp)[..., None]
    path = [current]
    for _ in range(steps):
        current = np.take_along_axis(f, current, axis=-1)
        path.append(current)
    return np.concatenate(path, axis=-1).astype(np.int64)


def cycle_from(next_state: np.ndarray, s0: int) -> np.ndarray:
    """Return the limit cycle that one map ``[S]`` runs into from ``s0``, as its joint states in the
    map's order starting from the first one the trajectory from ``s0`` reaches."""
    f = map_array(next_state)
    if f.ndim != 1:
        raise ValueError(f"next_state: expected one map [S], got shape {f.shape}")
    path = trajectory(f, s0, f.size)  # S steps: the last state is on the cycle, seen twice
    seen = np.flatnonzero(path == path[-1])
    period = int(seen[-1] - seen[-2])
    entry = int(np.argmax(np.isin(path, path[-period:])))
    return path[entry : entry + period]
