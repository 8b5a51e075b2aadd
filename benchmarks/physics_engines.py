"""Which way of stepping many MuJoCo robots at once is fastest here: the measurement behind
:mod:`hexapod_envs.physics.engine`'s choice.

Every way runs the same work: ``n`` robots walking the 3-zone tripod (each from another state of
its cycle), a decision step being two runs of substeps (the phased servo targets), with every
robot's ``qpos`` read after each run, as the backend reads it. The ways:

- ``mujoco.batch``: :class:`mujoco.batch.Batch` rows, stepped by MuJoCo's C threads (the one kept);
- ``MjData + threads``: one ``MjData`` per robot, ``mj_step`` (which releases the GIL) mapped over
  the robots by a Python ``ThreadPoolExecutor``;
- ``mujoco.rollout``: :func:`mujoco.rollout.rollout` of the robots' states with per-substep
  controls, its thread pool persistent, the last state carried to the next call.

    python -m benchmarks.physics_engines [--robots 10] [--decisions 100] [--threads 2]
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor

import mujoco
import mujoco.batch
import mujoco.rollout
import numpy as np

from hexapod_envs import HexapodConfig, HexapodModel
from hexapod_envs.analysis import tripod_cycle
from hexapod_envs.physics.mjcf import build_mjcf
from hexapod_envs.physics.params import PhysicsParams
from hexapod_envs.physics.postures import Postures


def tripod_controls(model: HexapodModel, params: PhysicsParams, robots: int, decisions: int):
    """``[decisions, 2 phases, robots, n_legs * 2]`` servo targets of the tripod's cycle, robot
    ``i`` starting ``i`` states into it."""
    zones = model.decode_state(tripod_cycle(model))  # [T, L]
    postures = Postures(model.discretization, params)
    phased = postures.targets(zones, np.roll(zones, -1, axis=0))  # [T, L, 2, 2]
    t = (np.arange(decisions)[:, None] + np.arange(robots)) % len(zones)  # [D, N]
    return phased[t].transpose(0, 3, 1, 2, 4).reshape(decisions, 2, robots, -1)


def recentre(qpos: np.ndarray, belt: int) -> None:
    """Move the belts back by whole metres, as the backend does, so that they never run out."""
    qpos[:, belt] -= np.trunc(qpos[:, belt])


def batch_way(m: mujoco.MjModel, controls, first: int, rest: int, threads: int) -> Callable:
    batch = mujoco.batch.Batch(m, controls.shape[2], nthread=threads)
    ctrl, qpos = batch.bind("ctrl"), batch.bind("qpos")
    belt = m.joint("belt").qposadr[0]

    def run() -> None:
        for step in controls:
            for phase, nstep in ((0, first), (1, rest)):
                ctrl[:] = step[phase]
                batch.step(nstep=nstep)
                qpos.copy()
            recentre(qpos, belt)

    return run


def data_way(m: mujoco.MjModel, controls, first: int, rest: int, threads: int) -> Callable:
    datas = [mujoco.MjData(m) for _ in range(controls.shape[2])]
    parts = np.array_split(np.arange(len(datas)), threads)
    pool = ThreadPoolExecutor(threads)
    belt = m.joint("belt").qposadr[0]

    def advance(robots, ctrl, nstep) -> None:
        for i in robots:
            datas[i].ctrl[:] = ctrl[i]
            mujoco.mj_step(m, datas[i], nstep=nstep)

    def run() -> None:
        for step in controls:
            for phase, nstep in ((0, first), (1, rest)):
                list(pool.map(advance, parts, [step[phase]] * threads, [nstep] * threads))
                qpos = np.stack([d.qpos for d in datas])
            recentre(qpos, belt)
            for d, q in zip(datas, qpos[:, belt], strict=True):
                d.qpos[belt] = q

    return run


def rollout_way(m: mujoco.MjModel, controls, first: int, rest: int, threads: int) -> Callable:
    datas = [mujoco.MjData(m) for _ in range(threads)]
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    state = np.zeros((controls.shape[2], mujoco.mj_stateSize(m, spec)))
    for row in state:
        mujoco.mj_getState(m, datas[0], row, spec)
    qpos = slice(1, 1 + m.nq)  # after the time
    belt = 1 + m.joint("belt").qposadr[0]

    def run() -> None:
        nonlocal state
        for step in controls:
            for phase, nstep in ((0, first), (1, rest)):
                ctrl = np.repeat(step[phase][:, None], nstep, axis=1)
                out, _ = mujoco.rollout.rollout(m, datas, state, ctrl, persistent_pool=True)
                state = out[:, -1]
                state[:, qpos].copy()
            recentre(state, belt)

    return run


WAYS = {"mujoco.batch": batch_way, "MjData + threads": data_way, "mujoco.rollout": rollout_way}


def measure(
    robots: int, decisions: int, threads: int, repeats: int = 4
) -> dict[str, tuple[float, float]]:
    """Each way's robot decision steps per second of wall time and per second of CPU time (all
    threads'), each the best of ``repeats`` timings, the ways timed in turn within every repeat
    so that they see the same spells of a busy machine. On a busy machine the wall times mislead
    and the CPU times rank the ways as an idle one would (their threads scale alike)."""
    params = PhysicsParams()
    model = HexapodModel(HexapodConfig(zones=3))
    m = mujoco.MjModel.from_xml_string(build_mjcf(model.morphology, params))
    controls = tripod_controls(model, params, robots, decisions)
    first = round(params.phase_delay * params.frame_skip)
    runs = {
        name: way(m, controls, first, params.frame_skip - first, threads)
        for name, way in WAYS.items()
    }
    wall, cpu = dict.fromkeys(runs, np.inf), dict.fromkeys(runs, np.inf)
    for run in runs.values():
        run()  # warm up
    for _ in range(repeats):
        for name, run in runs.items():
            start, used = time.perf_counter(), time.process_time()
            run()
            wall[name] = min(wall[name], time.perf_counter() - start)
            cpu[name] = min(cpu[name], time.process_time() - used)
    work = robots * decisions
    return {name: (work / wall[name], work / cpu[name]) for name in runs}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--robots", type=int, default=10)
    parser.add_argument("--decisions", type=int, default=100)
    parser.add_argument("--threads", type=int, default=2)
    args = parser.parse_args()
    print(f"{'way':18s} {'robot-steps/s':>14s} {'per CPU second':>15s}")
    for name, (wall, cpu) in measure(args.robots, args.decisions, args.threads).items():
        print(f"{name:18s} {wall:14.0f} {cpu:15.0f}")


if __name__ == "__main__":
    main()
