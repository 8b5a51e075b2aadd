"""Throughput rows of the MuJoCo body: the tripods' speeds and falls, the speed of one robot and
of a batch, and the agreement with the kinematic model.

- gaits: the kinematic optimum (3 zones, from ``BCBCBC``) and the ``ABDDCC`` tripod (4 zones) over
  100 steps against two thirds of their kinematic speeds, no fall; every leg staying (about 0
  clicks, no fall); every leg lifted (a fall); the same tripods on the ground rig, reported;
- speed: one physics env (``KafkaPhysics``, 3 pairs) taking random actions, in decision steps per
  second, against its own robot stepped the same way without the env (the adapter's cost); one
  robot (3 pairs, one thread) walking the tripod, against a floor measured in the same run, bare
  ``mj_step`` of the same substeps on one ``MjData``; and the physics of the paper's experiment
  for 10 seeds, 10 robots x 3000 steps, on two threads (robot steps only), and the experiment
  itself learned on the body: cooperative Q-learning, 300 episodes x 10 steps of ``KafkaPhysics``
  for 10 seeds in one :func:`agents.batched.learn_seeds` call;
- agreement: :func:`hexapod_envs.physics.measure_agreement` for 3 and 4 zones, the fall agreement
  against the agreement of independent falls at the same two rates (chance).

:func:`rows` are every one of them, as ``hexapod throughput`` shows them.
"""

from __future__ import annotations

import time

import mujoco
import numpy as np

from benchmarks.throughput.timing import BANK, Row, best_times, parallel_steps
from hexapod_envs import HexapodConfig, HexapodModel, kafka_physics_v0
from hexapod_envs.analysis import solve_average_reward, tripod_cycle, tripod_policy
from hexapod_envs.physics import PhysicsParams, PhysicsRobotBatch, measure_agreement, walk_body
from hexapod_envs.physics.engine import default_threads
from hexapod_envs.walking import walk


def gait_rows(steps: int = 100) -> list[Row]:
    kafka = HexapodModel(HexapodConfig(zones=3, init="BCBCBC"))
    cruse = HexapodModel(HexapodConfig(zones=4))
    gaits = {
        "3 zones, kinematic optimum from BCBCBC": (
            kafka,
            solve_average_reward(kafka).policy,
            kafka.init,
        ),
        "4 zones, ABDDCC tripod": (
            cruse,
            tripod_policy(cruse),
            cruse.decode_state(tripod_cycle(cruse)[0]),
        ),
    }
    rows = []
    for rig in ("treadmill", "ground"):
        params = PhysicsParams(rig=rig)
        for (label, (model, policy, init)), ideal in zip(gaits.items(), (6.0, 4.0), strict=True):
            walked = walk_body(model, policy, steps, params=params, init=init)
            speed, falls = float(walked.speed[0]), int(walked.falls[0])
            target = f">= {2 * ideal / 3:.2f} clicks/step, no fall"
            passed = speed >= 2 * ideal / 3 - 5e-3 and falls == 0
            if rig == "ground":
                target, passed = "reported", True
            rows.append(
                Row(
                    f"{rig}: {label}, {steps} steps",
                    speed,
                    "clicks/step",
                    None,
                    None,
                    target,
                    passed,
                )
            )
            rows.append(Row(f"{rig}: {label}, falls", falls, "falls", None, None, target, passed))
    stay = np.zeros(kafka.n_states, dtype=np.int64)
    stayed = walk_body(kafka, stay, 20)
    rows.append(
        Row(
            "treadmill: every leg staying, 20 steps",
            float(stayed.speed[0]),
            "clicks/step",
            None,
            None,
            "|speed| < 0.1, no fall",
            bool(abs(stayed.speed[0]) < 0.1 and stayed.falls[0] == 0),
        )
    )
    lifted = walk_body(kafka, stay, 5, init="AAAAAA")
    rows.append(
        Row(
            "treadmill: every leg lifted, 5 steps",
            int(lifted.falls[0]),
            "falls",
            None,
            None,
            "5 falls",
            bool(lifted.falls[0] == 5),
        )
    )
    return rows


def env_rows(steps: int, repeats: int, seed: int = 0) -> list[Row]:
    """Return the ``KafkaPhysics`` parallel env (its 10-step episodes, resets included) taking
    random valid actions, against a robot of the same body taking the same joint actions and resets
    without the env."""
    env = kafka_physics_v0.parallel_env()
    model = env.model
    robot = env.make_robots(1)  # one robot: one thread
    rng = np.random.default_rng(seed)
    joint = rng.integers(0, model.n_joint_actions, size=BANK)
    bank = [
        dict(zip(env.possible_agents, model.decode_action(a).tolist(), strict=True)) for a in joint
    ]
    run_env = parallel_steps(env, bank, seed)
    robot.reset(rng)

    def run_robot(n: int) -> None:
        for t in range(n):
            if robot.steps[0] >= env.max_cycles:
                robot.reset(rng)
            robot.step_one(int(joint[t % BANK]), rng)

    env_time, robot_time = best_times([run_env, run_robot], steps, repeats)
    rate, floor = steps / env_time, steps / robot_time
    label = "physics env, KafkaPhysics (3 pairs), random actions, one thread"
    return [
        Row(label, rate, "steps/s", None, None, ">= 300 steps/s", rate >= 300),
        Row.against(
            f"{label}, vs its robot without the env",
            rate,
            "steps/s",
            floor,
            0.85,
            "the robot's own steps",
        ),
    ]


def speed_rows(seeds: int, steps: int, repeats: int) -> list[Row]:
    model = HexapodModel(HexapodConfig(zones=3, init="BCBCBC"))
    policy = solve_average_reward(model).policy
    params = PhysicsParams()
    one = PhysicsRobotBatch(model, 1, params, n_threads=1)
    rng = np.random.default_rng(0)
    one.reset(rng)
    data = mujoco.MjData(one.simulation.mj_model)
    data.qpos[:] = one.simulation.qpos[0]
    n = 300

    def robot(k: int) -> None:
        walk(one, policy, k, rng)

    def bare(k: int) -> None:
        for _ in range(k):
            mujoco.mj_step(one.simulation.mj_model, data, nstep=params.frame_skip)

    robot_time, floor_time = best_times([robot, bare], n, repeats)
    rate, floor = n / robot_time, n / floor_time
    cpu = time.process_time()
    robot(n)
    cpu_rate = n / (time.process_time() - cpu)
    rows = [
        Row(
            "one robot, 3 pairs, one thread",
            rate,
            "steps/s",
            None,
            None,
            ">= 300 steps/s",
            rate >= 300,
        ),
        Row.against(
            "one robot, vs bare mj_step of its substeps",
            rate,
            "steps/s",
            floor,
            0.7,
            "the bare physics",
        ),
    ]
    rows.append(
        Row(
            "one robot, per CPU second (what a busy machine's wall clock hides)",
            cpu_rate,
            "steps/s",
            None,
            None,
            ">= 300 steps/s",
            cpu_rate >= 300,
        )
    )
    batch = PhysicsRobotBatch(model, seeds, params, n_threads=2)
    batch.reset(rng)
    start, cpu = time.perf_counter(), time.process_time()
    walk(batch, policy, steps, rng)
    scale = 3000 / steps
    taken = (time.perf_counter() - start) * scale
    cpu_per_core = (time.process_time() - cpu) * scale / 2
    label = f"{seeds} robots x 3000 steps, two threads, robot steps only" + (
        "" if steps == 3000 else f" (from {steps} steps)"
    )
    rows.append(Row(label, taken, "s", None, None, "<= 60 s", taken <= 60))
    rows.append(
        Row(
            f"{label}, CPU seconds per core",
            cpu_per_core,
            "s",
            None,
            None,
            "<= 60 s",
            cpu_per_core <= 60,
        )
    )
    return rows


def agreement_rows(pairs: int) -> list[Row]:
    rows = []
    for zones in (3, 4):
        a = measure_agreement(HexapodModel(HexapodConfig(zones=zones)), pairs=pairs)
        chance = a.chance
        rows.append(
            Row(
                f"agreement, {zones} zones, {pairs} pairs: fall_agreement",
                a.fall_agreement,
                "",
                chance,
                a.fall_agreement / chance if chance > 0 else None,
                "> chance (independent falls at the same rates)",
                a.fall_agreement > chance,
            )
        )
        for name in (
            "kinematic_falls",
            "physics_falls",
            "reward_correlation",
            "clicks_correlation",
            "next_state_agreement",
        ):
            rows.append(
                Row(
                    f"agreement, {zones} zones, {pairs} pairs: {name}",
                    getattr(a, name),
                    "",
                    None,
                    None,
                    "reported",
                    True,
                )
            )
    return rows


def learn_seeds_row(seeds: int, steps: int) -> Row:
    """Return the paper's Kafka experiment (cooperative Q-learning, shared role tables, 3000 steps)
    learned on the body for ``seeds`` seeds in one ``learn_seeds`` call, in seconds (timed over
    ``steps`` steps and scaled to 3000: the learners' time is linear in their steps)."""
    from agents.batched import learn_seeds

    env = kafka_physics_v0.parallel_env()
    start = time.perf_counter()
    learn_seeds("cooperative_q", env, range(seeds), steps=steps, share="roles")
    taken = (time.perf_counter() - start) * 3000 / steps
    threads = default_threads(seeds)
    label = (
        f"cooperative_q, paper's experiment on the body ({threads} "
        f"thread{'s' if threads > 1 else ''}), {seeds} seeds batched"
    ) + ("" if steps == 3000 else f" (from {steps} steps)")
    return Row(label, taken, "s", None, None, "<= 60 s", taken <= 60)


def rows(quick: bool = False, seed: int = 0) -> list[Row]:
    """Measure every row of the body: the gaits, the speeds and the agreement (``quick``: shorter
    timings, fewer agreement pairs)."""
    repeats = 2 if quick else 5
    measured = gait_rows()
    measured += env_rows(200 if quick else 600, repeats, seed)
    measured += speed_rows(10, 300 if quick else 3000, repeats)
    measured.append(learn_seeds_row(10, 300 if quick else 3000))
    return measured + agreement_rows(300 if quick else 2000)
