"""Tabular learners batched over seeds (:func:`agents.batched.learn_seeds`) against ordinary runs.

The paper's Kafka experiment (300 episodes x 10 steps from BCBCBC, ``share="roles"``, linear
``p_explore`` from 1 to 0, gamma 0.9), timed three ways: ``--seeds`` seeds in one batched call
(target: 1000 seeds in 5 s), one seed in a batched call and one seed through the ordinary
``learn()`` on the PettingZoo env (target for one seed: 0.5 s). Every timing is the best of
``--repeats`` after a warm-up and includes making the env and the learners. Before timing, the
batched learners are checked to be identical to ordinary runs (arrays and generator state).

When a target is missed (or with ``--profile``), the batched call is run once more under cProfile
and the functions that bound it are printed.

    python benchmarks/batched_learners.py [--seeds 1000] [--learner cooperative_q] [--repeats 3]
"""

from __future__ import annotations

import argparse
import cProfile
import io
import pstats
import time
from collections.abc import Callable, Sequence

from agents.batched import LEARNERS, learn_seeds
from agents.schedules import LinearSchedule
from benchmarks.reproduce.kafka import EPISODES, HORIZON, train

TARGET_BATCH = 5.0  # seconds, for 1000 seeds
TARGET_SEED = 0.5  # seconds, for one seed
GAMMA = 0.9


def batched(name: str, seeds: Sequence[int], steps: int = EPISODES * HORIZON) -> list:
    """The paper's experiment for every seed, in one batched call (``train``'s arguments)."""
    return learn_seeds(
        name,
        "Kafka",
        seeds,
        steps=steps,
        share="roles",
        gamma=GAMMA,
        exploration=LinearSchedule(1.0, 0.0),
    )


def best_time(run: Callable[[], object], repeats: int) -> float:
    """The best wall time of ``run()`` over ``repeats`` timings, after one untimed run."""
    run()
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        run()
        times.append(time.perf_counter() - start)
    return min(times)


def check_identical(name: str, seeds: Sequence[int]) -> None:
    """The batched learners are the ordinary runs' (else the timings would compare nothing)."""
    for seed, learner in zip(seeds, batched(name, seeds), strict=True):
        want = train(name, seed, gamma=GAMMA)
        same = learner.rng.bit_generator.state == want.rng.bit_generator.state and all(
            learner.arrays[key].tobytes() == array.tobytes() for key, array in want.arrays.items()
        )
        if not same:
            raise AssertionError(f"{name}, seed {seed}: the batched learner differs")


def profile(run: Callable[[], object], lines: int) -> str:
    profiler = cProfile.Profile()
    profiler.runcall(run)
    out = io.StringIO()
    pstats.Stats(profiler, stream=out).sort_stats("tottime").print_stats(lines)
    return out.getvalue()


def main(argv: Sequence[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seeds", type=int, default=1000, help="seeds batched (default 1000)")
    parser.add_argument(
        "--learner", default="cooperative_q", choices=sorted(LEARNERS), help="the learner"
    )
    parser.add_argument("--repeats", type=int, default=3, help="timings per case (default 3)")
    parser.add_argument("--profile", action="store_true", help="profile the batched call")
    parser.add_argument("--profile-lines", type=int, default=15, help="functions to print")
    args = parser.parse_args(argv)
    for option in ("seeds", "repeats", "profile_lines"):
        if getattr(args, option) < 1:
            parser.error(f"--{option.replace('_', '-')}: expected an integer >= 1")
    name, seeds = args.learner, range(args.seeds)

    check_identical(name, [0, 1])
    batch_time = best_time(lambda: batched(name, seeds), args.repeats)
    seed_time = best_time(lambda: batched(name, [0]), args.repeats)
    learn_time = best_time(lambda: train(name, 0, gamma=GAMMA), args.repeats)

    print(
        f"{name} on Kafka: {EPISODES} episodes x {HORIZON} steps, share='roles'; best of "
        f"{args.repeats} after a warm-up; batched learners checked identical to learn()"
    )
    rows = [  # label, seconds, target (None: none)
        (f"{args.seeds} seeds, batched", batch_time, TARGET_BATCH if args.seeds == 1000 else None),
        ("1 seed, batched", seed_time, TARGET_SEED),
        ("1 seed, learn()", learn_time, None),
    ]
    missed = False
    for label, seconds, target in rows:
        verdict = "the reference" if label.endswith("learn()") else ""
        if target is not None:
            verdict = f"target {target:g} s: {'met' if seconds <= target else 'MISSED'}"
            missed = missed or seconds > target
        print(f"{label:<22} {seconds:8.3f} s  {verdict}")
    per_seed = batch_time / args.seeds
    print(
        f"batched, per seed: {per_seed * 1e3:.2f} ms ({learn_time / per_seed:.0f} times faster "
        "than learn())"
    )
    if missed or args.profile:
        print(f"\ncProfile of the batched call ({args.seeds} seeds), by own time:")
        print(profile(lambda: batched(name, seeds), args.profile_lines))


if __name__ == "__main__":
    main()
