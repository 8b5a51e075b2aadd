"""The paper's Figure 3 (section 3): phi_tripod, the GA's tripod controller on Cruse.

A genetic algorithm evolves CA lookup tables (one per leg role, mirrored legs sharing one) until its
best controller reaches the tripod from as many initial conditions as mirrored shared tables allow,
the symmetry bound 4032 / 4096 (the paper's 98.4%), or until the effort's generation cap. Then:
its gait diagram from one random initial condition (left of the paper's figure), the attractor basin
portrait of its largest basin (right), and the best fitness per generation. The same job goes past
the bound with unshared tables (:mod:`benchmarks.reproduce.beyond`).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from agents.controller import LookupTableController
from agents.ga import GenerationCallback, GeneticAlgorithm
from benchmarks.commands.common import initial_zones
from benchmarks.display import attractor_summary, cycle_summary
from benchmarks.files import write_csv, write_text
from benchmarks.reproduce import beyond
from benchmarks.reproduce.gait_png import GaitPanel, gait_figure
from benchmarks.sweep import plots
from benchmarks.sweep.plots import save_png
from hexapod_envs import analysis, cruse_v0
from hexapod_envs.model import HexapodModel

PAPER_REACH = 0.984
"""The paper's Figure 3: phi_tripod reaches the tripod from 98.4% of the initial conditions."""
GAIT_STEPS = 24
"""Columns of the gait diagram after the initial condition."""

FILES = {
    "gait_text": "figure3_gait.txt",
    "gait_png": "figure3_gait.png",
    "portrait": "figure3_portrait.png",
    "fitness_csv": "figure3_fitness.csv",
    "fitness_png": "figure3_fitness.png",
    "controller": "figure3_controller.json",
}


class StopAtFitness(GenerationCallback):
    """Stops the GA once its best fitness reaches ``target``."""

    def __init__(self, target: float) -> None:
        self.target = target

    def on_generation(self) -> bool:
        return self.learner.history[-1]["best"] < self.target - 1e-12


@dataclass(frozen=True)
class Figure3:
    """The evolved controller and what the figure shows of it."""

    ga: GeneticAlgorithm
    controller: LookupTableController
    model: HexapodModel
    bound: float
    reach: float
    start: str
    gait: str
    cycle: str
    attractors: str
    attractor: np.ndarray
    """The limit cycle with the largest basin (the tripod, once it is found), in order."""
    basin_size: int
    """How many joint states run into it."""

    @property
    def reached_bound(self) -> bool:
        return self.reach >= self.bound - 1e-12


def evolve(seed: int, generations: int) -> Figure3:
    """Run the GA (seeded with ``seed``) for at most ``generations``; describe its best."""
    env = cruse_v0.parallel_env()
    model = env.model
    bound = analysis.symmetry_bound(model)
    ga = GeneticAlgorithm(env, seed=seed)
    ga.learn(env, generations=generations, callbacks=[StopAtFitness(bound)])
    controller = ga.greedy_controller()
    policy = controller.joint_policy(model)
    cycle_id, cycles = controller.attractors(model)
    sizes = np.bincount(cycle_id)
    largest = int(np.argmax(sizes))
    start = initial_zones(model, None, seed)
    return Figure3(
        ga=ga,
        controller=controller,
        model=model,
        bound=bound,
        reach=controller.reach_fraction(model),
        start=start,
        gait=controller.gait_diagram(model, start, GAIT_STEPS),
        cycle=cycle_summary(model, policy, start),
        attractors=attractor_summary(model, policy),
        attractor=cycles[largest],
        basin_size=int(sizes[largest]),
    )


def fitness_figure(figure3: Figure3):
    """Best and mean fitness per generation, against the symmetry bound and the paper's 98.4%."""
    from matplotlib.figure import Figure

    history = figure3.ga.history
    generation = [h["generation"] for h in history]
    figure = Figure(figsize=(7.0, 4.0), layout="constrained")
    ax = figure.subplots()
    ax.plot(generation, [100 * h["best"] for h in history], label="best controller")
    ax.plot(generation, [100 * h["mean"] for h in history], label="population mean")
    bound = f"symmetry bound {100 * figure3.bound:.4g}%"
    ax.axhline(100 * figure3.bound, color="grey", linestyle="--", label=bound)
    ax.axhline(100 * PAPER_REACH, color="tab:red", linestyle=":", label="paper: 98.4%")
    ax.set_xlabel("generation")
    plots.integer_ticks(ax)
    ax.set_ylabel("fitness: initial conditions reaching the tripod (%)")
    ax.set_ylim(-2, 102)
    ax.set_title("GA on Cruse: fitness of phi_tripod per generation", fontsize=10)
    ax.legend(fontsize=8, loc="center right")
    return figure


def write(figure3: Figure3, out: Path) -> list[str]:
    """Write the figure's files into ``out``; returns their names."""
    model, states = figure3.model, figure3.model.n_states
    write_text(out / FILES["gait_text"], f"{figure3.gait}\n{figure3.cycle}\n")
    panel = GaitPanel(figure3.gait, f"phi_tripod from the random initial condition {figure3.start}")
    save_png(gait_figure([panel], model.discretization), out / FILES["gait_png"])
    gait = analysis.classify_cycle(model, figure3.attractor)
    what = "the tripod" if gait.is_tripod else f"a {gait.period}-cycle (not the tripod)"
    figure3.controller.portrait(
        model,
        out / FILES["portrait"],
        figure3.attractor,
        title=f"phi_tripod: basin of {what}, {figure3.basin_size} of {states} joint states",
    )
    write_csv(
        out / FILES["fitness_csv"],
        ["generation", "best_fitness", "mean_fitness", "best_states"],
        [
            [h["generation"], h["best"], h["mean"], round(h["best"] * states)]
            for h in figure3.ga.history
        ],
    )
    save_png(fitness_figure(figure3), out / FILES["fitness_png"])
    figure3.controller.save(out / FILES["controller"])
    return list(FILES.values())


def job(seed: int, generations: int, sweeps: int, out: str) -> dict:
    """Evolve φ_tripod, write Figure 3, go past the symmetry bound (``sweeps`` of local search
    at most); what the report needs."""
    figure3 = evolve(seed, generations)
    files = write(figure3, Path(out))
    past = beyond.extend(figure3.controller, seed, sweeps, Path(out))
    texts = {"gait": figure3.gait, "cycle": figure3.cycle, "attractors": figure3.attractors}
    return {
        "figure3": {**headline(figure3), "ga_seed": seed, **texts},
        "beyond": past,
        "files": [*files, *past.pop("files")],
    }


def headline(figure3: Figure3) -> dict:
    """Return the numbers of results.json."""
    states = figure3.model.n_states
    return {
        "generations": figure3.ga.generation,
        "reach_fraction": figure3.reach,
        "reach_states": round(figure3.reach * states),
        "symmetry_bound": figure3.bound,
        "symmetry_bound_states": round(figure3.bound * states),
        "reached_bound": figure3.reached_bound,
        "joint_states": states,
        "initial_condition": figure3.start,
    }
