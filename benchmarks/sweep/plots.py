"""The report's figures (matplotlib's object API, no pyplot state), written atomically as PNG."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from benchmarks.sweep.aggregate import Run, groups_of, mean_curve
from hexapod_envs.files import write_atomically


def _figure(n_panels: int, width: float = 5.0, height: float = 3.4):
    from matplotlib.figure import Figure

    cols = min(3, max(1, n_panels))
    rows = -(-max(1, n_panels) // cols)
    figure = Figure(figsize=(width * cols, height * rows), layout="constrained")
    axes = figure.subplots(rows, cols, squeeze=False).ravel()
    for ax in axes[n_panels:]:
        ax.set_visible(False)
    return figure, axes


def save_png(figure, path: str | Path) -> None:
    write_atomically(path, lambda file: figure.savefig(file, format="png", dpi=100))


def _panels(runs: Sequence[Run]) -> dict[tuple[str, str], dict[str, list[Run]]]:
    """(env, variant) -> learner label -> runs."""
    panels: dict[tuple[str, str], dict[str, list[Run]]] = {}
    for group, members in groups_of(runs).items():
        algo, env, variant, _, options = group
        label = algo if options == "default" else f"{algo} ({options})"
        panels.setdefault((env, variant), {}).setdefault(label, []).extend(members)
    return panels


def learning_curves(runs: Sequence[Run], seed: int, confidence: float = 0.95):
    """A panel per (env variant, curve kind); per learner the mean curve over its seeds and a
    shaded bootstrap interval of the mean."""
    rng = np.random.default_rng(seed)
    panels: dict[tuple, list[tuple[str, dict[str, Any]]]] = {}
    for (env, variant), learners in _panels(runs).items():
        for label, members in learners.items():
            curve = mean_curve(members, rng, confidence)
            if curve is not None:
                kind = (curve["x_label"], curve["y_label"])
                panels.setdefault((env, variant, *kind), []).append((label, curve))
    figure, axes = _figure(len(panels))
    for ax, ((env, variant, x_label, y_label), curves) in zip(axes, panels.items(), strict=False):
        for label, curve in curves:
            (line,) = ax.plot(curve["x"], curve["mean"], label=f"{label} (n={curve['n']})")
            ax.fill_between(
                curve["x"], curve["low"], curve["high"], color=line.get_color(), alpha=0.25
            )
        ax.set_title(f"{env}\n{variant}", fontsize=9)
        ax.set_xlabel(x_label)
        ax.set_ylabel(y_label)
        ax.legend(fontsize=8)
    if not panels:
        axes[0].set_visible(True)
        axes[0].text(0.5, 0.5, "no learning curves recorded", ha="center", va="center")
    return figure


def final_speeds(runs: Sequence[Run], metric: str = "speed"):
    """A panel per env variant: per learner the distribution over seeds of the final greedy
    controller's ``metric`` (a box and every seed as a point), with the DP optimum dashed."""
    panels = _panels(runs)
    figure, axes = _figure(len(panels))
    for ax, ((env, variant), learners) in zip(axes, panels.items(), strict=False):
        labels = list(learners)
        values = [
            [r.metrics[metric] for r in learners[label] if r.metrics.get(metric) is not None]
            for label in labels
        ]
        positions = np.arange(1, len(labels) + 1)
        ax.boxplot(values, positions=positions, widths=0.5)
        for position, vals in zip(positions, values, strict=True):
            jitter = np.linspace(-0.12, 0.12, len(vals)) if len(vals) > 1 else [0.0]
            ax.plot(position + np.asarray(jitter), vals, "o", alpha=0.6, markersize=4)
        optima = {r.metrics.get("optimal_gain") for m in learners.values() for r in m} - {None}
        if metric == "speed" and len(optima) == 1:
            ax.axhline(optima.pop(), linestyle="--", color="grey", label="DP optimum")
            ax.legend(fontsize=8)
        ax.set_xticks(positions, labels, rotation=20, fontsize=8)
        ax.set_title(f"{env}\n{variant}", fontsize=9)
        ax.set_ylabel(f"final {metric} (clicks/step)" if metric == "speed" else f"final {metric}")
    return figure


def training_curve(curve: dict[str, Any], title: str):
    """One run's learning curve."""
    figure, axes = _figure(1, width=6.0, height=3.6)
    axes[0].plot(curve["x"], curve["y"])
    axes[0].set_xlabel(curve["x_label"])
    axes[0].set_ylabel(curve["y_label"])
    axes[0].set_title(title, fontsize=9)
    return figure
