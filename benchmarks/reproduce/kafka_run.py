"""The paper's section 5 run, shared by Figures 5 and 6: cooperative Q-learning on Kafka.

300 episodes of 10 steps from BCBCBC (3000 time steps), one table per leg role (``Q_f, Q_c,
Q_r``), the paper's linear ``p_explore`` from 1 to 0 over the run. It is the run a sweep makes for
``cooperative_q`` on Kafka with the same seed (so it is also one of the baselines' seeds), with
recorders on every step: the reward, the odometer, ``p_explore`` and the legs' zones.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from agents.callbacks import Callback, CurveRecorder
from agents.controller import LookupTableController
from benchmarks.reproduce import scoring
from benchmarks.reproduce.kafka import LEARNER_OPTIONS, STEPS
from benchmarks.reproduce.training import kafka_spec
from benchmarks.sweep import runner
from benchmarks.sweep.grid import RunSpec
from benchmarks.sweep.plugins import hexapod_model_or_none
from hexapod_envs.model import HexapodModel

LEARNER = "cooperative_q"


class ZoneRecorder(Callback):
    """Per step, every leg's zone before the step and whether the step fell.

    A leg observes itself first (egocentric order), so its own zone is the first component of its
    ``multidiscrete`` observation.
    """

    def __init__(self) -> None:
        self.zones: list[list[int]] = []
        self.fallen: list[bool] = []

    def on_step(self, transition, infos: dict) -> bool:
        observations = transition.observations
        self.zones.append([int(np.ravel(observations[a])[0]) for a in self.learner.layout.agents])
        self.fallen.append(any(bool(info.get("fallen", False)) for info in infos.values()))
        return True


@dataclass(frozen=True)
class KafkaRun:
    """The recorded run and its greedy controller."""

    spec: RunSpec
    model: HexapodModel
    reward: np.ndarray  # [T] the team reward of each step
    odometer: np.ndarray  # [T] the treadmill's odometer after each step, over the whole run
    p_explore: np.ndarray  # [T] the exploration probability of each step
    episode: np.ndarray  # [T] the episode of each step
    zones: np.ndarray  # [T, n_legs] the zones before each step
    fallen: np.ndarray  # [T] the step fell
    controller: LookupTableController
    metrics: dict  # the exact scores of the greedy controller (benchmarks.reproduce.scoring)

    @property
    def steps(self) -> int:
        return int(self.reward.size)


def run_kafka(seed: int, long_run_steps: int) -> KafkaRun:
    """Train cooperative Q-learning for the paper's 3000 steps with recorders; score it."""
    spec = kafka_spec(LEARNER, LEARNER_OPTIONS, seed, STEPS, long_run_steps)
    env, learner = runner.build(spec)
    curves, zones = CurveRecorder(), ZoneRecorder()
    learner.learn(env, **spec.budget, callbacks=[curves, zones])
    controller = learner.greedy_controller()
    arrays = curves.arrays()
    model = hexapod_model_or_none(env)
    return KafkaRun(
        spec=spec,
        model=model,
        reward=arrays["step_reward"],
        odometer=arrays["run_odometer"],
        p_explore=arrays["step_p_explore"],
        episode=arrays["step_episode"],
        zones=np.array(zones.zones, dtype=np.int64),
        fallen=np.array(zones.fallen, dtype=bool),
        controller=controller,
        metrics=scoring.score(model, [controller], int(env.max_cycles), long_run_steps)[0],
    )
