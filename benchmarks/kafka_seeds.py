"""The paper's Kafka experiment for every tabular learner, over many seeds.

Barfoot, Earon & D'Eleuterio, section 5: the ``Kafka`` preset (3 zones, full coupling, cyclic
basis), one table per leg role shared by the mirrored legs (``share="roles"``: ``Q_f, Q_c, Q_r``),
300 episodes of 10 steps from ``BCBCBC`` (a budget of 3000 steps, so that ``p_explore`` falls
linearly per time step from ``--p0`` to 0 at the end of the run, as in the paper's Figure 5).
After learning, the greedy controller walks one 10-step episode from ``BCBCBC``; its return is
reported as a fraction of the dynamic-programming optimum (60 clicks).

Prints, per learner: the mean, standard deviation and 95% interval of the mean (Student t; it may
pass 1 when most seeds reach the optimum) of that fraction over the seeds, and how many seeds
reached the optimum. A row for random lookup tables (one per seed) gives the baseline.

    python benchmarks/kafka_seeds.py --seeds 20
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable, Sequence

import numpy as np

from agents.base import run_episode
from agents.batched import learn_seeds
from agents.controller import LookupTableController
from agents.layout import TableLayout
from agents.registry import LEARNERS, TABULAR_LEARNERS
from agents.schedules import LinearSchedule
from hexapod_envs import kafka_v0
from hexapod_envs.analysis.optimal import best_return

EPISODES = 300
HORIZON = 10
START = "BCBCBC"

# two-sided 97.5% quantiles of Student's t for 1..30 degrees of freedom (then the normal's 1.96)
T_975 = (12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179,
         2.160, 2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064, 2.060,
         2.056, 2.052, 2.048, 2.045, 2.042)  # fmt: skip


def greedy_return(controller: LookupTableController) -> float:
    """The controller's return over one Kafka episode (10 steps from BCBCBC)."""
    return run_episode(kafka_v0.parallel_env(), controller.act, seed=0).team_return


def random_controller(seed: int) -> LookupTableController:
    """A uniformly random lookup table per leg role."""
    layout = TableLayout.from_env(kafka_v0.parallel_env(), share="roles")
    rng = np.random.default_rng(seed)
    tables = {}
    for key in layout.tables:
        n_obs, n_actions = layout.table_shape(key)
        tables[key] = rng.integers(0, n_actions, size=n_obs)
    return LookupTableController(layout, tables)


def hyperparameters(p0: float, gamma: float) -> dict:
    """The paper's learner arguments: one table per leg role, linear p_explore from ``p0`` to 0."""
    return {"share": "roles", "gamma": gamma, "exploration": LinearSchedule(p0, 0.0)}


def train(name: str, seed: int, p0: float = 1.0, gamma: float = 0.9, callbacks=None):
    """The paper's experiment for one learner and seed; returns the trained learner."""
    env = kafka_v0.parallel_env()
    learner = LEARNERS[name](env, seed=seed, **hyperparameters(p0, gamma))
    return learner.learn(env, steps=EPISODES * HORIZON, callbacks=callbacks)


def train_seeds(name: str, seeds: Sequence[int], p0: float = 1.0, gamma: float = 0.9) -> list:
    """:func:`train` for every seed, learned in lockstep: the same learners as separate runs
    (:mod:`agents.batched`), in a fraction of the time."""
    env = kafka_v0.parallel_env()
    return learn_seeds(name, env, seeds, steps=EPISODES * HORIZON, **hyperparameters(p0, gamma))


def summary(fractions: Sequence[float]) -> tuple[float, float, float, float]:
    """Mean, standard deviation and the 95% Student-t interval of the mean."""
    x = np.asarray(fractions, dtype=np.float64)
    mean = float(x.mean())
    std = float(x.std(ddof=1)) if x.size > 1 else 0.0
    t = T_975[x.size - 2] if 2 <= x.size <= len(T_975) + 1 else 1.96
    half = t * std / math.sqrt(x.size)
    return mean, std, mean - half, mean + half


def run(
    learners: Sequence[str], seeds: Sequence[int], p0: float, gamma: float, print_fn: Callable
) -> dict[str, np.ndarray]:
    optimum = best_return(kafka_v0.parallel_env().model, START, HORIZON)
    print_fn(
        f"Kafka: {EPISODES} episodes x {HORIZON} steps from {START}, share='roles', linear "
        f"p_explore {p0} -> 0, gamma={gamma}, {len(seeds)} seeds; optimum {optimum:g} clicks"
    )
    print_fn(f"{'learner':<15} {'mean':>6} {'std':>6} {'95% interval':>16} {'optimal':>8}")
    results = {}
    rows: list[tuple[str, Callable[[], list[LookupTableController]]]] = [
        ("random tables", lambda: [random_controller(seed) for seed in seeds])
    ]
    rows += [
        (
            name,
            lambda name=name: [x.greedy_controller() for x in train_seeds(name, seeds, p0, gamma)],
        )
        for name in learners
    ]
    for label, controllers in rows:
        fractions = np.array([greedy_return(c) / optimum for c in controllers()])
        if fractions.max() > 1 + 1e-9:
            raise AssertionError(f"{label}: a return above the optimum: {fractions.max()}")
        mean, std, low, high = summary(fractions)
        reached = int(np.sum(fractions > 1 - 1e-9))
        print_fn(
            f"{label:<15} {mean:6.3f} {std:6.3f} [{low:6.3f}, {high:6.3f}] "
            f"{reached:>4}/{len(seeds)}"
        )
        results[label] = fractions
    return results


def main(argv: Sequence[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seeds", type=int, default=20, help="seeds per learner (default 20)")
    parser.add_argument("--first-seed", type=int, default=0, help="the first seed (default 0)")
    parser.add_argument(
        "--learners",
        nargs="+",
        default=list(TABULAR_LEARNERS),
        choices=TABULAR_LEARNERS,
        help="learners to run (default: every tabular learner)",
    )
    parser.add_argument("--p0", type=float, default=1.0, help="initial p_explore (default 1)")
    parser.add_argument("--gamma", type=float, default=0.9, help="discount (default 0.9)")
    args = parser.parse_args(argv)
    if args.seeds < 2:
        parser.error(f"--seeds: expected an integer >= 2, got {args.seeds}")
    if args.first_seed < 0:
        parser.error(f"--first-seed: expected an integer >= 0, got {args.first_seed}")
    seeds = range(args.first_seed, args.first_seed + args.seeds)
    run(args.learners, seeds, args.p0, args.gamma, print)


if __name__ == "__main__":
    main()
