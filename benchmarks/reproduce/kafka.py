"""The paper's Kafka experiment (section 5), for any tabular learner and any number of seeds.

The ``Kafka`` preset (3 zones, full coupling, cyclic basis), one table per leg role shared by the
mirrored legs (``share="roles"``: ``Q_f, Q_c, Q_r``), 300 episodes of 10 steps from ``BCBCBC``: a
budget of 3000 steps, so that ``p_explore`` falls linearly per time step from its start (1) to 0
at the end of the run, as in the paper's Figure 5. After learning, the greedy controller walks one
10-step episode from ``BCBCBC``; its return is scored against the dynamic-programming optimum (60
clicks).
"""

from __future__ import annotations

import numpy as np

from agents.base import run_episode
from agents.controller import LookupTableController
from agents.layout import TableLayout
from agents.schedules import LinearSchedule
from hexapod_envs import kafka_v0

EPISODES = 300
HORIZON = 10
START = "BCBCBC"
STEPS = EPISODES * HORIZON
"""The paper's run: 300 episodes of 10 steps from BCBCBC, 3000 time steps."""
GAMMA = 0.9
"""The discount of every learner here (the paper leaves it open; agents.q_learning's default)."""
LEARNER_OPTIONS = {"share": "roles"}
"""The paper's learner options as a sweep run gives them: mirrored legs share a table (``Q_f, Q_c,
Q_r``); :data:`GAMMA` and the linear ``p_explore`` from 1 to 0 over the run are the learners'
defaults."""
PAPER_SPEED = 6.0
"""The paper's Figure 5: the learned speed, "around 6 click/time-step" (the tripod's)."""


def hyperparameters(p0: float = 1.0, gamma: float = GAMMA, **others) -> dict:
    """Return the paper's learner arguments (:data:`LEARNER_OPTIONS`) with ``gamma``, a linear
    ``p_explore`` from ``p0`` to 0 over the run, and any ``others`` (``initial_value``, ...)."""
    return {**LEARNER_OPTIONS, "gamma": gamma, "exploration": LinearSchedule(p0, 0.0), **others}


def greedy_return(controller: LookupTableController) -> float:
    """Return the controller's return over one Kafka episode (10 steps from BCBCBC)."""
    return run_episode(kafka_v0.parallel_env(), controller.act, seed=0).team_return


def random_controller(seed: int, env=None) -> LookupTableController:
    """Return a uniformly random lookup table per leg role, for ``env`` (Kafka by default)."""
    layout = TableLayout.from_env(env or kafka_v0.parallel_env(), share="roles")
    rng = np.random.default_rng(seed)
    tables = {}
    for key in layout.tables:
        n_obs, n_actions = layout.table_shape(key)
        tables[key] = rng.integers(0, n_actions, size=n_obs)
    return LookupTableController(layout, tables)
