"""The paper's Figure 6: gait diagrams of four 100-step windows of the Figure 5 run.

Each window shows the zones of the legs before each of its steps (a new episode starts from BCBCBC
every 10 steps, marked by a line); ``X`` in the ``fall`` row marks a column the robot fell into.
How regular the gait has become is measured per window: its speed, its falls, and how many
different gaits its episodes walk (1 once every episode repeats the same 10 steps).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from benchmarks.files import write_text
from benchmarks.reproduce.gait_png import GaitPanel, gait_figure
from benchmarks.reproduce.kafka import STEPS
from benchmarks.reproduce.kafka_run import KafkaRun
from benchmarks.sweep.plots import save_png
from hexapod_envs.rendering import gait_diagram

FILES = {"figure": "figure6.png", "text": "figure6_gaits.txt"}
WINDOW = 100
"""Steps per gait diagram of Figure 6."""
WINDOW_STARTS = (0, 1000, 2000, STEPS - WINDOW)
"""Where the four windows of Figure 6 begin."""


@dataclass(frozen=True)
class Window:
    start: int
    text: str  # the gait diagram
    episode_starts: tuple[int, ...]  # columns where an episode starts (after the first)
    speed: float  # clicks walked per step
    falls: int
    episodes: int  # episodes that lie wholly inside the window
    distinct: int  # distinct zone sequences among them
    p_explore: tuple[float, float]  # at the first and the last step

    @property
    def title(self) -> str:
        return (
            f"steps {self.start}-{self.start + WINDOW - 1}: p_explore {self.p_explore[0]:.2f}"
            f" to {self.p_explore[1]:.2f}, {self.speed:.2f} clicks/step, {self.falls} falls, "
            f"{self.distinct} different gaits in {self.episodes} episodes"
        )


def window(run: KafkaRun, start: int) -> Window:
    """Return the window of :data:`WINDOW` steps from ``start`` (which must fit in the run)."""
    if not 0 <= start <= run.steps - WINDOW:
        raise ValueError(f"start: expected a step in [0, {run.steps - WINDOW}], got {start}")
    steps = np.arange(start, start + WINDOW)
    episode = run.episode[steps]
    before = run.episode[steps - 1] if start > 0 else np.r_[-1, episode[:-1]]
    continues = episode == before  # the column follows the previous step, not a reset
    fell_into = continues & run.fallen[np.maximum(steps - 1, 0)]
    walked = run.odometer[steps[-1]] - (run.odometer[start - 1] if start > 0 else 0.0)
    text = gait_diagram(
        run.model.discretization,
        run.model.morphology.names,
        run.zones[steps],
        odometer=float(walked),
        fallen=fell_into,
    )
    ids, counts = np.unique(episode, return_counts=True)
    whole = ids[counts == np.bincount(run.episode)[ids]]  # every step of the episode is here
    gaits = {run.zones[run.episode == e].tobytes() for e in whole}
    return Window(
        start=start,
        text=text,
        episode_starts=tuple((np.flatnonzero(~continues[1:]) + 1).tolist()),
        speed=float(walked / WINDOW),
        falls=int(run.fallen[steps].sum()),
        episodes=len(whole),
        distinct=len(gaits),
        p_explore=(float(run.p_explore[steps[0]]), float(run.p_explore[steps[-1]])),
    )


def windows(run: KafkaRun) -> list[Window]:
    return [window(run, start) for start in WINDOW_STARTS]


def write(run: KafkaRun, out: Path) -> list[str]:
    shown = windows(run)
    write_text(out / FILES["text"], "".join(f"{w.title}\n{w.text}\n\n" for w in shown))
    panels = [GaitPanel(w.text, w.title, w.start, w.episode_starts) for w in shown]
    title = f"Gait diagrams during the run (cooperative Q-learning, seed {run.spec.seed})"
    save_png(gait_figure(panels, run.model.discretization, title), out / FILES["figure"])
    return list(FILES.values())


def headline(run: KafkaRun) -> list[dict]:
    """Per window: its numbers, its title and its gait diagram."""
    return [
        {
            "start": w.start,
            "speed": w.speed,
            "falls": w.falls,
            "episodes": w.episodes,
            "distinct_gaits": w.distinct,
            "p_explore": list(w.p_explore),
            "title": w.title,
            "text": w.text,
        }
        for w in windows(run)
    ]
