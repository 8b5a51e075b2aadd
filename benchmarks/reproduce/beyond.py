"""Past the paper's 98.4%: φ_tripod with six unshared tables reaches the tripod from every start.

The symmetry bound (the 64 mirror-symmetric joint states of 4096 never reach the tripod) binds
only controllers whose mirrored legs share one table. Give every leg its own table, start from
φ_tripod (each role's table copied to both legs of the pair: the same controller, 4032/4096), and
flip one basis behaviour at a time: each sweep scores every single flip of every gene exactly
(the GA's fitness) and keeps the best one while it raises the reach. A few flips at states only
the symmetric starts visit break the symmetry there, and every joint state reaches the tripod.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from agents.controller import LookupTableController
from agents.ga import GeneticAlgorithm
from benchmarks.display import attractor_summary, cycle_summary
from benchmarks.files import write_text
from benchmarks.reproduce.gait_png import GaitPanel, gait_figure
from benchmarks.sweep.plots import save_png
from hexapod_envs import analysis, cruse_v0

FILES = {
    "controller": "beyond_controller.json",
    "portrait": "beyond_portrait.png",
    "gait_png": "beyond_gait.png",
    "gait_text": "beyond_gait.txt",
}
FLIP_BATCH = 128
"""Flipped genomes scored at once."""
ACTION_NAMES = {"cyclic": ("stay", "advance")}


@dataclass(frozen=True)
class Flip:
    """One changed table entry: ``leg``'s action when it observes ``seen``."""

    leg: str
    seen: str  # the observed legs and zones, egocentric order: "L1 D, R1 C, L2 A"
    before: str
    after: str

    def __str__(self) -> str:
        return f"{self.leg}, seeing {self.seen}: {self.before} -> {self.after}"


def local_search(
    ga: GeneticAlgorithm, genome: np.ndarray, max_sweeps: int
) -> tuple[np.ndarray, list[float]]:
    """Steepest ascent over single-gene flips from ``genome``: the genome it ends with and the
    fitness after each sweep (the first entry: ``genome``'s). It stops at fitness 1, when no flip
    raises the fitness, or after ``max_sweeps`` sweeps."""
    genome = np.array(genome)
    history = [float(ga.fitness(genome))]
    genes = np.arange(ga.n_genes)
    for _ in range(max_sweeps):
        if history[-1] >= 1.0:
            break
        flips = np.repeat(genome[None], ga.n_genes, axis=0)
        flips[genes, genes] = (flips[genes, genes] + 1) % ga.gene_high
        fitness = np.concatenate(
            [ga.fitness(flips[i : i + FLIP_BATCH]) for i in range(0, ga.n_genes, FLIP_BATCH)]
        )
        best = int(np.argmax(fitness))
        if fitness[best] <= history[-1]:
            break
        genome, history = flips[best], [*history, float(fitness[best])]
    return genome, history


def flips(ga: GeneticAlgorithm, before: np.ndarray, after: np.ndarray) -> list[Flip]:
    """Return the table entries in which two genomes of ``ga`` differ, in words."""
    model = ga.model
    names, zones = model.morphology.names, model.discretization.names
    actions = ACTION_NAMES.get(model.config.basis, [str(a) for a in range(model.n_actions)])
    out = []
    for gene in np.flatnonzero(before != after):
        key = next(k for k, sl in ga.table_slices.items() if sl.start <= gene < sl.stop)
        leg = next(j for j, a in enumerate(ga.layout.agents) if ga.layout.groups[a] == key)
        index, k = int(gene - ga.table_slices[key].start), int(model.obs_sizes[leg])
        seen = (index // model.n_zones ** np.arange(k - 1, -1, -1)) % model.n_zones
        text = ", ".join(
            f"{names[j]} {zones[z]}" for j, z in zip(model.neighbours[leg], seen, strict=True)
        )
        out.append(Flip(key, text, actions[before[gene]], actions[after[gene]]))
    return out


def unshare(phi: LookupTableController, seed: int) -> tuple[GeneticAlgorithm, np.ndarray]:
    """Return a GA over six unshared tables on Cruse, and φ_tripod's tables as its genome."""
    ga = GeneticAlgorithm(cruse_v0.parallel_env(), share=None, seed=seed, population_size=4)
    genome = np.concatenate([phi.tables[phi.layout.groups[a]] for a in ga.layout.agents])
    return ga, genome


def slowest_symmetric_start(model, successors: np.ndarray) -> int:
    """Return the mirror-symmetric joint state that takes longest to reach its limit cycle."""
    on_cycle = np.zeros(model.n_states, dtype=bool)
    on_cycle[analysis.settle(successors)] = True
    states = analysis.symmetric_states(model)
    current, steps = states.copy(), np.zeros(states.size, dtype=np.int64)
    while not on_cycle[current].all():
        steps += ~on_cycle[current]
        current = np.where(on_cycle[current], current, successors[current])
    return int(states[np.argmax(steps)])


def extend(phi: LookupTableController, seed: int, sweeps: int, out: Path) -> dict:
    """Search from φ_tripod with unshared tables (at most ``sweeps`` sweeps), write its files;
    returns what the report says."""
    ga, start = unshare(phi, seed)
    genome, history = local_search(ga, start, sweeps)
    model = ga.model
    tables = {key: genome[sl] for key, sl in ga.table_slices.items()}
    controller = LookupTableController(ga.layout, tables)
    successors = controller.successors(model)
    reach = controller.reach_fraction(model)
    symmetric = slowest_symmetric_start(model, successors)
    init = model.discretization.format(model.decode_state(symmetric))
    path = analysis.trajectory(successors, symmetric, model.n_states)
    tripod = analysis.tripod_cycle(model)
    steps = int(np.argmax(np.isin(path, tripod))) + 2 * tripod.size
    gait = controller.gait_diagram(model, init, steps)
    policy = controller.joint_policy(model)
    write_text(out / FILES["gait_text"], f"{gait}\n{cycle_summary(model, policy, init)}\n")
    title = f"six unshared tables from the mirror-symmetric start {init}"
    save_png(gait_figure([GaitPanel(gait, title)], model.discretization), out / FILES["gait_png"])
    controller.portrait(
        model,
        out / FILES["portrait"],
        tripod,
        title=f"φ_tripod with six unshared tables: the tripod's basin, "
        f"{round(reach * model.n_states)} of {model.n_states} joint states",
    )
    controller.save(out / FILES["controller"])
    return {
        "reach_states": round(reach * model.n_states),
        "joint_states": model.n_states,
        "reach_fraction": reach,
        "start_states": round(history[0] * model.n_states),
        "sweeps": len(history) - 1,
        "genes": ga.n_genes,
        "history_states": [round(h * model.n_states) for h in history],
        "flips": [str(f) for f in flips(ga, start, genome)],
        "symmetric_start": init,
        "gait": gait,
        "attractors": attractor_summary(model, policy),
        "files": list(FILES.values()),
    }
