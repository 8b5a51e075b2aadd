"""The paper's section 3 in full: a GA evolves CA lookup tables on Cruse until the tripod is
reached from as many joint states as mirrored shared tables allow (4032 / 4096 = 98.4%).

Prints the best (and mean) fitness per generation, the time and generation at which the target
fitness was first reached, the cost of the fitness call per controller (best of ``--repeats``
timings of one population, after a warm-up), the best controller's gait from one start and its
gait report, and saves the best controller as JSON (and, with ``--portrait``, its basin portrait).

    python benchmarks/ga_tripod.py [--seed 0] [--population-size 100] [--generations 300]
        [--output ga_tripod.json]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from agents.ga import CROSSOVERS, SELECTIONS, GenerationCallback, GeneticAlgorithm
from hexapod_envs import cruse_v0
from hexapod_envs.analysis import gaits, symmetry


class Report(GenerationCallback):
    """Prints every generation and notes when the target fitness is first reached."""

    def __init__(self, target: float, stop: bool) -> None:
        self.target, self.stop = target, stop
        self.reached: dict | None = None

    def on_training_start(self) -> None:
        self.show(self.learner.history[-1])

    def on_generation(self) -> bool:
        entry = self.learner.history[-1]
        self.show(entry)
        if self.reached is None and entry["best"] >= self.target:
            self.reached = entry
        return not (self.stop and self.reached is not None)

    def show(self, entry: dict) -> None:
        n = self.learner.model.n_states
        print(
            f"generation {entry['generation']:4d}  best {entry['best'] * n:6.0f}/{n}  "
            f"mean {entry['mean'] * n:7.1f}  {entry['seconds']:7.2f} s",
            flush=True,
        )


def fitness_cost(ga: GeneticAlgorithm, repeats: int) -> float:
    """Milliseconds per controller of one vectorised fitness call over the population."""
    ga.fitness(ga.population)
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        ga.fitness(ga.population)
        times.append(time.perf_counter() - start)
    return 1e3 * min(times) / ga.population.shape[0]


def parse_args(argv=None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--population-size", type=int, default=100)
    parser.add_argument("--generations", type=int, default=300, help="the most generations")
    parser.add_argument("--selection", choices=SELECTIONS, default="tournament")
    parser.add_argument("--tournament-size", type=int, default=3)
    parser.add_argument("--truncation-fraction", type=float, default=0.5)
    parser.add_argument("--crossover", choices=CROSSOVERS, default="uniform")
    parser.add_argument("--crossover-rate", type=float, default=0.9)
    parser.add_argument("--mutation-rate", type=float, default=0.005)
    parser.add_argument("--elitism", type=int, default=2)
    parser.add_argument("--no-shaping", action="store_true", help="rank by fitness alone")
    parser.add_argument(
        "--target-fitness",
        type=float,
        default=None,
        help="the fitness whose first time is reported (default: the symmetry bound 4032/4096)",
    )
    parser.add_argument(
        "--keep-going", action="store_true", help="run every generation, not stop at the target"
    )
    parser.add_argument("--repeats", type=int, default=5, help="timings of the fitness call")
    parser.add_argument("--output", type=Path, default=Path("ga_tripod.json"))
    parser.add_argument("--portrait", type=Path, default=None, help="write the basin PNG here")
    return parser.parse_args(argv)


def main(argv=None) -> int:
    args = parse_args(argv)
    env = cruse_v0.parallel_env()
    model = env.model
    ga = GeneticAlgorithm(
        env,
        seed=args.seed,
        population_size=args.population_size,
        selection=args.selection,
        tournament_size=args.tournament_size,
        truncation_fraction=args.truncation_fraction,
        crossover=args.crossover,
        crossover_rate=args.crossover_rate,
        mutation_rate=args.mutation_rate,
        elitism=args.elitism,
        shaping=not args.no_shaping,
    )
    bound = symmetry.symmetry_bound(model)
    target = bound if args.target_fitness is None else args.target_fitness
    print(
        f"Cruse: {ga.n_genes} genes per controller, population {args.population_size}; "
        f"symmetry bound {bound * model.n_states:.0f}/{model.n_states} = {bound:.4%}"
    )
    report = Report(target, stop=not args.keep_going)
    ga.learn(env, generations=args.generations, callbacks=[report])

    if report.reached is None:
        print(f"target {target * model.n_states:.0f}/{model.n_states} not reached")
    else:
        print(
            f"reached {report.reached['best'] * model.n_states:.0f}/{model.n_states} at "
            f"generation {report.reached['generation']} after {report.reached['seconds']:.2f} s"
        )
    print(f"fitness call: {fitness_cost(ga, args.repeats):.3f} ms per controller")
    last = ga.history[-1]
    if last["generation"] > 0:
        per = 1e3 * last["seconds"] / last["generation"] / args.population_size
        print(f"whole generation (scoring, ranking, breeding): {per:.3f} ms per controller")

    controller = ga.greedy_controller()
    cycle_id, cycles = controller.attractors(model)
    index = int(np.argmax(np.bincount(cycle_id)))  # the largest basin: the tripod's, once found
    gait = gaits.classify_cycle(model, cycles[index])
    basin = np.flatnonzero(cycle_id == index)
    print(
        f"best controller: fitness {ga.best_fitness:.4%}, {len(cycles)} attractors; the largest "
        f"basin ({basin.size} states) runs into a {gait.period}-cycle at {gait.speed:.1f} "
        f"clicks/step, tripod={gait.is_tripod}"
    )
    start = int(basin[np.random.default_rng(args.seed).integers(basin.size)])
    init = model.discretization.format(model.decode_state(start))
    print(f"gait diagram from {init}, a random start in that basin:")
    print(controller.gait_diagram(model, init, 18))
    controller.save(args.output)
    print(f"saved the best controller to {args.output}")
    if args.portrait is not None:
        print(f"basin portrait: {controller.portrait(model, args.portrait, cycles[index])}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
