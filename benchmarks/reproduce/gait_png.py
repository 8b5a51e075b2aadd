"""A gait diagram as a picture: a row per leg, a column per step, zones coloured, letters drawn.

It draws the text of :func:`hexapod_envs.rendering.gait_diagram` (the leg rows, the ``fall`` row
when a step fell, the odometer line), so that a picture and its text never disagree.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from hexapod_envs.zones import FOOT_AIRBORNE, FOOT_BACK, FOOT_FRONT, Discretization

GROUND_COLOURS = {FOOT_FRONT: "#1b5e20", FOOT_BACK: "#81c784"}
AIR_COLOURS = ("#e3f2fd", "#90caf9")
"""Airborne zones get these in cycle order: the air is blue, the ground green."""
FALL_COLOUR = "#c62828"
CELL_INCHES = 0.17


@dataclass(frozen=True)
class GaitPanel:
    """One diagram of a figure: the text of ``gait_diagram``, a title, the time of its first
    column, and the columns before which a new episode starts (drawn as lines)."""

    text: str
    title: str
    first_step: int = 0
    episode_starts: Sequence[int] = field(default_factory=tuple)


def parse_gait(text: str) -> tuple[list[str], list[str], str | None]:
    """Return ``(labels, rows, caption)`` of a gait diagram's text (the caption: its odometer
    line)."""
    labels, rows, caption = [], [], None
    for line in text.splitlines():
        if line.startswith("odometer "):
            caption = line
            continue
        parts = line.split()
        if len(parts) != 2:
            raise ValueError(f"text: expected 'label zones' lines, got {line!r}")
        labels.append(parts[0])
        rows.append(parts[1])
    if not rows or len({len(row) for row in rows}) != 1:
        raise ValueError(f"text: expected a gait diagram of equal rows, got {text!r}")
    return labels, rows, caption


def zone_colours(discretization: Discretization) -> list[str]:
    """Return a colour per zone: shades of blue in the air, dark green in front, light green
    behind."""
    colours, air = [], iter(AIR_COLOURS * discretization.n_zones)
    for code in discretization.foot_code:
        colours.append(next(air) if code == FOOT_AIRBORNE else GROUND_COLOURS[int(code)])
    return colours


def zone_legend(discretization: Discretization) -> list[tuple[str, str]]:
    """Return ``(colour, "A in the air")`` per zone."""
    where = {FOOT_AIRBORNE: "in the air", FOOT_FRONT: "ground, front", FOOT_BACK: "ground, back"}
    codes = discretization.foot_code.tolist()
    colours = zone_colours(discretization)
    return [
        (colour, f"{name} {where[code]}")
        for name, code, colour in zip(discretization.names, codes, colours, strict=True)
    ]


def draw_gait(ax, panel: GaitPanel, discretization: Discretization, fontsize: float) -> None:
    """Draw one diagram on ``ax``."""
    from matplotlib.colors import to_rgb

    labels, rows, caption = parse_gait(panel.text)
    letters = np.array([list(row) for row in rows])  # [rows, T]
    names = discretization.names
    colours = {n: to_rgb(c) for n, c in zip(names, zone_colours(discretization), strict=True)}
    colours.update({".": (1.0, 1.0, 1.0), "X": to_rgb(FALL_COLOUR)})
    ax.imshow(
        np.array([[colours[c] for c in row] for row in letters]),
        aspect="auto",
        interpolation="nearest",
    )
    for letter, colour in colours.items():  # one collection per letter: text per cell is slow
        y, x = np.nonzero(letters == letter)
        if letter != "." and y.size:
            ink = "white" if sum(colour) < 1.2 else "black"
            marker = f"$\\mathregular{{{letter}}}$"
            ax.scatter(x, y, s=fontsize**2, marker=marker, c=ink, linewidths=0)
    for start in panel.episode_starts:
        ax.axvline(start - 0.5, color="black", linewidth=1.2)
    n_steps = letters.shape[1]
    ticks = np.arange(0, n_steps, 10 if n_steps > 30 else 2)
    ax.set_xticks(ticks, [str(panel.first_step + t) for t in ticks], fontsize=8)
    ax.set_yticks(np.arange(len(labels)), labels, fontsize=9)
    ax.tick_params(length=0)
    ax.set_xlabel("time step" + (f"   ({caption})" if caption else ""), fontsize=9)
    ax.set_title(panel.title, fontsize=10, loc="left")


def gait_figure(panels: Sequence[GaitPanel], discretization: Discretization, title: str = ""):
    """Return a figure of one or more gait diagrams stacked, with a legend of the zones."""
    from matplotlib.figure import Figure
    from matplotlib.patches import Patch

    n_steps = max(len(parse_gait(p.text)[1][0]) for p in panels)
    n_rows = max(len(parse_gait(p.text)[0]) for p in panels)
    width = min(18.0, max(7.0, CELL_INCHES * n_steps + 1.2))
    height = len(panels) * (0.28 * n_rows + 0.9) + 0.6
    figure = Figure(figsize=(width, height), layout="constrained")
    axes = figure.subplots(len(panels), 1, squeeze=False)[:, 0]
    cell_points = 72 * (width - 1.2) / n_steps
    for ax, panel in zip(axes, panels, strict=True):
        draw_gait(ax, panel, discretization, fontsize=float(np.clip(0.62 * cell_points, 5, 10)))
    handles = [Patch(color=c, label=text) for c, text in zone_legend(discretization)]
    figure.legend(
        handles=handles, loc="outside lower center", ncol=len(handles), fontsize=9, frameon=False
    )
    if title:
        figure.suptitle(title, fontsize=11)
    return figure
