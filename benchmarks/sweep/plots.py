"""The report's figures (matplotlib's object API, no pyplot state), written atomically as PNG.

Every figure says what it shows in words (a learner's name, the env variant), draws the DP optimum
of its variant where a curve or a score has one, and gives panels that compare learners one y
scale.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from benchmarks.sweep.aggregate import Run, groups_of, mean_curve
from hexapod_envs.files import write_atomically

LEARNER_NAMES = {
    "random tables": "random tables",
    "cooperative_q": "cooperative Q (the paper's)",
    "independent_q": "independent Q",
    "distributed_q": "distributed Q",
    "hysteretic_q": "hysteretic Q",
    "fmq": "FMQ",
    "lenient_q": "lenient Q",
    "central_dqn": "central DQN (SB3)",
    "shared_dqn": "leg-shared DQN (SB3)",
    "ga": "genetic algorithm",
}
"""How the built-in learners are named in titles and legends (others keep their name), in the
order panels show them."""

OPTIMUM_STYLE = {"color": "black", "linestyle": "--", "linewidth": 1.2}

REFERENCES = {
    "speed": ("optimal_gain", "DP optimum"),
    "reward_rate": ("optimal_gain", "DP optimum"),
    "greedy_return": ("optimal_return", "DP optimum"),
    "return_ratio": (None, "DP optimum"),
    "speed_ratio": (None, "DP optimum"),
}
"""Per metric, the metric holding its DP optimum (None: the optimum is 1, a ratio's) and its
label."""

METRIC_LABELS = {
    "speed": "long-run speed (clicks/step)",
    "reward_rate": "long-run reward (clicks/step, falls penalised)",
    "greedy_return": "greedy episode return (clicks)",
    "return_ratio": "greedy episode return / DP optimum",
    "speed_ratio": "long-run reward / DP optimum",
    "fall_rate": "falls per step",
}


def learner_name(algo: str) -> str:
    return LEARNER_NAMES.get(algo, algo)


def env_name(env: str) -> str:
    """Return ``"hexapod_envs/Kafka-v0"`` -> ``"Kafka"``; other ids unchanged."""
    name = env.rpartition(":")[2].rpartition("/")[2]
    return name[: -len("-v0")] if name.endswith("-v0") else name


def variant_name(env: str, options: dict[str, Any]) -> str:
    """Return the env and its options in words: ``"Kafka"``, ``"Kafka, p_fail 0.1"``, ``"Kafka, L2
    stuck"``."""
    words = []
    for option, value in sorted(options.items()):
        if option == "faults" and isinstance(value, dict):
            words += [f"{leg} {fault}" for leg, fault in sorted(value.items())] or ["no faults"]
        else:
            words.append(f"{option} {value}")
    return ", ".join([env_name(env), *words])


def run_title(spec: dict[str, Any]) -> str:
    """Return a run in words: ``"hysteretic Q-learning on Kafka, seed 0"``."""
    learner = learner_name(spec["algo"])
    return f"{learner} on {variant_name(spec['env'], spec['env_options'])}, seed {spec['seed']}"


def _grid(rows: int, cols: int, width: float = 5.0, height: float = 3.4):
    """A figure and its axes ``[rows, cols]``."""
    from matplotlib.figure import Figure

    figure = Figure(figsize=(width * cols, height * rows), layout="constrained")
    return figure, figure.subplots(rows, cols, squeeze=False)


def _figure(n_panels: int, width: float = 5.0, height: float = 3.4):
    """A figure of ``n_panels`` panels, at most three a row; its axes, flat."""
    cols = min(3, max(1, n_panels))
    figure, axes = _grid(-(-max(1, n_panels) // cols), cols, width, height)
    axes = axes.ravel()
    for ax in axes[n_panels:]:
        ax.set_visible(False)
    return figure, axes


def titled(figure, title: str):
    """Give ``figure`` the reports' title ``title``, at their one title size; return it."""
    figure.suptitle(title, fontsize=11)
    return figure


def save_png(figure, path: str | Path) -> None:
    write_atomically(path, lambda file: figure.savefig(file, format="png", dpi=100))


def share_y(axes: Sequence) -> None:
    """Give ``axes`` one y range: the union of theirs."""
    if axes:
        limits = np.array([ax.get_ylim() for ax in axes])
        for ax in axes:
            ax.set_ylim(limits[:, 0].min(), limits[:, 1].max())


def integer_ticks(ax, axis: str = "x") -> None:
    from matplotlib.ticker import MaxNLocator

    getattr(ax, f"{axis}axis").set_major_locator(MaxNLocator(integer=True))


def _panels(runs: Sequence[Run]) -> dict[tuple[str, str], dict[str, list[Run]]]:
    """(env, variant) -> learner label -> runs. A label is the learner's name, and its options
    where the panel has the learner with other options too."""
    panels: dict[tuple[str, str], dict[tuple, list[Run]]] = {}
    order = list(LEARNER_NAMES)
    groups = groups_of(runs)
    for group in sorted(
        groups, key=lambda g: (order.index(g[0]) if g[0] in order else len(order), g)
    ):
        members = groups[group]
        panels.setdefault(group[1:3], {})[group] = members
    out: dict[tuple[str, str], dict[str, list[Run]]] = {}
    for key, groups in panels.items():
        algos = [group[0] for group in groups]
        labels = out.setdefault(key, {})
        for group, members in groups.items():
            label = learner_name(group[0])
            if algos.count(group[0]) > 1:
                label += " (" + ", ".join(f"{k}={v}" for k, v in _options(members[0])) + ")"
            labels.setdefault(label, []).extend(members)
    return out


def _options(run: Run) -> list[tuple[str, str]]:
    """The run's learner options as ``(name, value text)`` pairs."""
    options = run.row["spec"]["learner_options"]
    return [(k, v if isinstance(v, str) else repr(v)) for k, v in options.items()]


def _title(members: dict[str, list[Run]], env: str) -> str:
    """The panel's env variant in words (from a run's options)."""
    run = next(iter(members.values()))[0]
    return variant_name(env, run.row["spec"]["env_options"])


def _optimum(members: Sequence[Run], metric: str | None) -> float | None:
    """The one DP optimum the runs' metric ``metric`` holds, None if none or several."""
    if metric is None:
        return 1.0
    values = {run.metrics.get(metric) for run in members} - {None}
    return values.pop() if len(values) == 1 else None


def learning_curves(runs: Sequence[Run], seed: int, confidence: float = 0.95):
    """Plot a panel per (env variant, curve kind); per learner the mean curve over its seeds and a
    shaded bootstrap interval of the mean; episode returns with the variant's DP best return.
    Panels of one kind share their y scale."""
    rng = np.random.default_rng(seed)
    panels: dict[tuple, list[tuple[str, dict[str, Any], list[Run]]]] = {}
    for (env, _), learners in _panels(runs).items():
        title = _title(learners, env)
        for label, members in learners.items():
            curve = mean_curve(members, rng, confidence)
            if curve is not None:
                kind = (curve["x_label"], curve["y_label"])
                panels.setdefault((title, *kind), []).append((label, curve, members))
    figure, axes = _figure(len(panels), width=7.0 if len(panels) == 1 else 5.0, height=4.0)
    kinds: dict[str, list] = {}
    for ax, ((title, x_label, y_label), curves) in zip(axes, panels.items(), strict=False):
        for label, curve, _ in curves:
            (line,) = ax.plot(curve["x"], curve["mean"], label=f"{label} (n={curve['n']})")
            ax.fill_between(
                curve["x"], curve["low"], curve["high"], color=line.get_color(), alpha=0.25
            )
        members = [run for _, _, group in curves for run in group]
        best = _optimum(members, "optimal_return") if y_label == "return" else None
        if best is not None:
            ax.axhline(best, **OPTIMUM_STYLE, label=f"DP optimum: {best:g}")
        if x_label == "generation":
            integer_ticks(ax)
        ax.set_title(title, fontsize=10)
        ax.set_xlabel(x_label)
        ax.set_ylabel("episode return (clicks)" if y_label == "return" else y_label)
        ax.legend(fontsize=7, loc="lower right")
        kinds.setdefault(y_label, []).append(ax)
    for group in kinds.values():
        share_y(group)
    if not panels:
        axes[0].set_visible(True)
        axes[0].text(0.5, 0.5, "no learning curves recorded", ha="center", va="center")
    return figure


def final_speeds(runs: Sequence[Run], metrics: Sequence[str] = ("speed",)):
    """Plot a row of panels per metric, a panel per env variant: per learner the distribution over
    seeds of the final greedy controller's metric (a box and every seed as a point), with the
    variant's DP optimum dashed. The panels of a row share their y scale."""
    panels = _panels(runs)
    width = 1.2 + 0.55 * max((len(learners) for learners in panels.values()), default=1)
    figure, rows = _grid(len(metrics), max(1, len(panels)), width=max(3.2, width), height=3.8)
    for metric, row in zip(metrics, rows, strict=True):
        for ax, ((env, _), learners) in zip(row, panels.items(), strict=False):
            _scores_panel(ax, learners, metric)
            ax.set_title(_title(learners, env), fontsize=10)
        share_y(list(row))
        row[0].set_ylabel(METRIC_LABELS.get(metric, f"final {metric}"))
    return figure


def _scores_panel(ax, learners: dict[str, list[Run]], metric: str) -> None:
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
    reference, name = REFERENCES.get(metric, (False, ""))
    if reference is not False:
        best = _optimum([r for m in learners.values() for r in m], reference)
        if best is not None:
            ax.axhline(best, **OPTIMUM_STYLE, label=f"{name}: {best:.3g}")
            ax.legend(fontsize=8)
    ax.set_xticks(positions, labels, rotation=35, ha="right", fontsize=8)


def training_curve(curve: dict[str, Any], title: str, optimum: float | None = None):
    """Plot one run's learning curve, with its DP optimum (the best episode return) when given."""
    figure, axes = _figure(1, width=6.0, height=3.6)
    ax = axes[0]
    ax.plot(curve["x"], curve["y"], label="learner")
    if optimum is not None:
        ax.axhline(optimum, **OPTIMUM_STYLE, label=f"DP optimum: {optimum:g}")
        ax.legend(fontsize=8)
    if curve["x_label"] == "generation":
        integer_ticks(ax)
    ax.set_xlabel(curve["x_label"])
    ax.set_ylabel("episode return (clicks)" if curve["y_label"] == "return" else curve["y_label"])
    ax.set_title(title, fontsize=9)
    return figure
