"""agents: learners and controllers for any PettingZoo ParallelEnv with discrete spaces."""

from agents.base import Episode, TabularLearner, Transition, TransitionBatch, run_episode
from agents.batched import learn_seeds
from agents.c_export import export_c
from agents.callbacks import (
    Callback,
    CallbackList,
    CurveRecorder,
    ProgressBarCallback,
    StopTrainingOnReturn,
)
from agents.controller import LookupTableController
from agents.export import ExportedController, export_json
from agents.layout import FlatSpace, TableLayout
from agents.q_learning import CooperativeQ, DistributedQ, HystereticQ, IndependentQ
from agents.registry import LEARNERS, Learner, register_learner
from agents.schedules import (
    ConstantSchedule,
    ExponentialSchedule,
    FloorSchedule,
    LinearSchedule,
    Schedule,
)
from agents.training import Budget

__all__ = [
    "LEARNERS",
    "Budget",
    "Callback",
    "CallbackList",
    "ConstantSchedule",
    "CooperativeQ",
    "CurveRecorder",
    "DistributedQ",
    "Episode",
    "ExponentialSchedule",
    "ExportedController",
    "FlatSpace",
    "FloorSchedule",
    "HystereticQ",
    "IndependentQ",
    "Learner",
    "LinearSchedule",
    "LookupTableController",
    "ProgressBarCallback",
    "Schedule",
    "StopTrainingOnReturn",
    "TableLayout",
    "TabularLearner",
    "Transition",
    "TransitionBatch",
    "export_c",
    "export_json",
    "learn_seeds",
    "register_learner",
    "run_episode",
]
