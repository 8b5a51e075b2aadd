"""The attractor basin portrait of the paper's Figure 3 (right), in the style of Wuensche.

The attractor cycle sits in the centre as a polygon; the transient states that run into it hang
off its states as trees, one ring further out per step away from the cycle, each edge pointing
from a state to its successor, so that the flow is inward, toward the attractor. A subtree gets an
angular wedge in proportion to its number of leaves (a radial tree layout), computed one depth
level at a time with array operations.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np

from hexapod_envs.analysis.attractors import is_cycle, map_array, settle
from hexapod_envs.files import write_atomically


def _depths(f: np.ndarray, in_cycle: np.ndarray, in_basin: np.ndarray) -> list[np.ndarray]:
    """The basin's states by distance to the cycle: ``levels[d]`` is depth ``d`` (0 = cycle)."""
    levels = [np.flatnonzero(in_cycle)]
    placed = in_cycle.copy()
    while True:
        last = np.zeros_like(placed)
        last[levels[-1]] = True
        level = np.flatnonzero(in_basin & ~placed & last[f])
        if level.size == 0:
            return levels
        placed[level] = True
        levels.append(level)


def radial_layout(next_state: np.ndarray, cycle: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Positions of the basin of ``cycle`` under the map ``next_state [S]``: the cycle on a circle
    of radius ``max(2, depth / 3)`` (room inside for its labels), then one unit further out per
    level of the trees.

    Returns:
        ``basin`` (the joint states of the basin, cycle first in its order) and ``xy [len, 2]``.
    """
    f = map_array(next_state)
    cycle = np.asarray(cycle)
    if f.ndim != 1 or not is_cycle(f, cycle):
        raise ValueError("cycle: expected a cycle of the map, its joint states in the map's order")
    in_cycle = np.zeros(f.size, dtype=bool)
    in_cycle[cycle] = True
    levels = _depths(f, in_cycle, in_cycle[settle(f)])
    levels[0] = cycle

    weight = np.zeros(f.size)  # leaves under each state (1 for a leaf), deepest level first
    for level in levels[:0:-1]:
        weight[level] = np.maximum(weight[level], 1.0)
        np.add.at(weight, f[level], weight[level])
    weight[cycle] = np.maximum(weight[cycle], 1.0)

    span = np.zeros(f.size)
    start = np.zeros(f.size)
    wedge = weight[cycle] + weight[cycle].mean()  # half shared evenly: the polygon stays open
    span[cycle] = 2 * np.pi * wedge / wedge.sum()
    start[cycle] = np.cumsum(span[cycle]) - span[cycle]
    radius = np.zeros(f.size)
    ring = max(2.0, len(levels) / 3)
    radius[cycle] = ring
    for depth, level in enumerate(levels[1:], start=1):
        parent = f[level]
        level = level[np.lexsort((level, parent))]  # siblings together, in state order
        parent = f[level]
        preceding = np.cumsum(weight[level]) - weight[level]  # exclusive running sum
        first = np.r_[True, parent[1:] != parent[:-1]]
        before = preceding - np.maximum.accumulate(np.where(first, preceding, 0.0))
        share = span[parent] / weight[parent]  # a parent's weight is its children's leaves
        start[level] = start[parent] + before * share
        span[level] = weight[level] * share
        radius[level] = ring + depth
    basin = np.concatenate(levels)
    angle = start[basin] + span[basin] / 2
    return basin, np.stack([radius[basin] * np.cos(angle), radius[basin] * np.sin(angle)], axis=1)


LABEL_OFFSET = 11.0
"""Points between a tree state and its label."""
CYCLE_LABEL_RADIUS = 0.62
"""A cycle state's label sits this fraction of the way from the centre to the state: inside the
polygon, clear of its arrows (the sides of a polygon of four or more stay beyond cos(pi / 4),
about 0.71, of the way out)."""


def _label(ax, xy: np.ndarray, text: str, on_cycle: bool) -> None:
    """Label a state away from its edges: a cycle state inside the polygon (the trees grow
    outward), a tree state just outside its node, on a white box."""
    style = {
        "ha": "center",
        "va": "center",
        "fontsize": 7,
        "family": "monospace",
        "color": "tab:red" if on_cycle else "0.15",
        "bbox": {"boxstyle": "round,pad=0.15", "facecolor": "white", "edgecolor": "none"},
        "zorder": 5,
    }
    if on_cycle:
        ax.annotate(text, tuple(xy), xytext=tuple(CYCLE_LABEL_RADIUS * xy), **style)
        return
    direction = xy / (float(np.hypot(*xy)) or 1.0)
    offset = tuple(LABEL_OFFSET * direction)
    ax.annotate(text, tuple(xy), xytext=offset, textcoords="offset points", **style)


def basin_portrait(
    next_state: np.ndarray,
    cycle,
    path: str | Path,
    *,
    labels: Callable[[np.ndarray], list[str]] | None = None,
    max_labels: int = 60,
    title: str | None = None,
    size: float = 8.0,
    dpi: int = 120,
) -> Path:
    """Draw the basin of ``cycle`` under ``next_state [S]`` and write it as a PNG (atomically).

    Args:
        next_state: the joint-state map of a deterministic controller.
        cycle: the attractor, its joint states in the map's order.
        path: where to write the PNG.
        labels: joint states -> their names (e.g. zone strings): every state is labelled when
            the basin has at most ``max_labels`` states, else the cycle's if it has at most 12.
        title: the figure title (default: the basin and cycle sizes).
        size, dpi: figure size in inches and resolution.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.collections import LineCollection
    from matplotlib.figure import Figure

    f = map_array(next_state)
    cycle = np.asarray(cycle)
    basin, xy = radial_layout(f, cycle)
    where = np.full(f.size, -1)
    where[basin] = np.arange(basin.size)
    n_cycle = cycle.size
    tree = basin[n_cycle:]

    fig = Figure(figsize=(size, size), dpi=dpi)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    ax.set_aspect("equal")
    ax.axis("off")
    edges = np.stack([xy[where[tree]], xy[where[f[tree]]]], axis=1)
    ax.add_collection(LineCollection(edges, colors="0.55", linewidths=0.6, zorder=1))
    garden = np.ones(f.size, dtype=bool)  # garden-of-Eden states: no predecessor at all
    garden[f] = False
    node = max(2.0, 40.0 / np.sqrt(basin.size))
    eden = garden[tree]
    ax.scatter(*xy[n_cycle:][~eden].T, s=node**2, c="0.25", zorder=2, linewidths=0)
    ax.scatter(*xy[n_cycle:][eden].T, s=node**2, facecolors="white", edgecolors="0.25", zorder=2)
    polygon = xy[:n_cycle]
    arrow = {"arrowstyle": "-|>", "color": "tab:red", "lw": 1.8, "shrinkA": 4, "shrinkB": 4}
    for a, b in zip(polygon, np.roll(polygon, -1, axis=0), strict=True):
        ax.annotate("", xy=b, xytext=a, zorder=3, arrowprops=arrow)
    ax.scatter(*polygon.T, s=(1.6 * node) ** 2, c="tab:red", zorder=4, linewidths=0)
    if labels is not None:
        shown = basin if basin.size <= max_labels else cycle[: max_labels if n_cycle <= 12 else 0]
        for state, text in zip(shown, labels(shown), strict=True):
            _label(ax, xy[where[state]], text, on_cycle=where[state] < n_cycle)
    low, high = xy.min(axis=0), xy.max(axis=0)
    pad = 0.06 * (high - low).max() + 0.5
    ax.set_xlim(low[0] - pad, high[0] + pad)
    ax.set_ylim(low[1] - pad, high[1] + pad)
    ax.set_title(title or f"basin of a {n_cycle}-cycle: {basin.size} of {f.size} joint states")

    return write_atomically(path, lambda file: fig.savefig(file, format="png"))
