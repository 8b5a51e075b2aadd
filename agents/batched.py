"""Tabular learners batched over seeds: N ``learn()`` runs in lockstep on N robots at once.

:func:`learn_seeds` learns N learners of one class and one set of hyperparameters, seeded
``seeds``, on N hexapod robots (the env's backend's) stepped as one batch, and returns N
ordinary learners whose arrays, counters and generator states are bit for bit those of N
separate runs::

    env = HexapodParallelEnv(**env_kwargs)
    [learner_cls(env, seed=s, **hyperparameters).learn(env, steps=...) for s in seeds]

It is the same learning loop as ``learn()`` (:func:`agents.training.learn_runs`), over the runs'
arrays stacked together and the envs' robots stepped as one batch, each drawing its random numbers
from its own episode's generator (:class:`agents.training.RobotRuns`): any subclass of
:class:`~agents.base.TabularLearner` whose ``update_batch`` keeps to its contract batches, on the
kinematic robots or any other backend's (the MuJoCo body).
With ``record="returns"`` it also gives each run's per-episode team returns (what its
``CurveRecorder`` would record), with ``record="steps"`` each step's reward, clicks and fall;
:func:`batchable` says beforehand whether a learner and env are batched.

Scope: episodes of equal length (``terminate_on_fall=False``); otherwise a ValueError.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from typing import Any

import numpy as np

from agents.base import TabularLearner
from agents.training import Budget, RobotRuns, Runs, callback_of, learn_runs
from hexapod_envs import validation as check
from hexapod_envs.backend import reset_init
from hexapod_envs.config import HexapodConfig
from hexapod_envs.model import HexapodModel
from hexapod_envs.parallel import HexapodParallelEnv
from hexapod_envs.presets import PRESETS

RECORDS = ("returns", "steps")
"""What :func:`learn_seeds` records besides the learners (its ``record``)."""


def learn_seeds(
    learner: str | type[TabularLearner],
    env: str | Mapping[str, Any] | HexapodParallelEnv,
    seeds: Iterable[int],
    *,
    episodes: int | None = None,
    steps: int | None = None,
    reset_options: Mapping[str, Any] | None = None,
    progress_bar: bool = False,
    record: str | None = None,
    **hyperparameters: Any,
) -> list[TabularLearner] | tuple[list[TabularLearner], np.ndarray | dict[str, np.ndarray]]:
    """Learn one learner per seed, in lockstep; see the module docstring for what is identical.

    Args:
        learner: a :class:`~agents.base.TabularLearner` subclass, or its name in
            :data:`agents.registry.LEARNERS`.
        env: a preset name (``"Kafka"``, ``"Cruse"``, ...), the keyword arguments of
            :class:`HexapodParallelEnv` (``max_cycles`` included), or such an env, of any backend
            (its spaces, ``max_cycles`` and robots are used; it is not stepped): the env each
            separate run learns on.
        seeds: one learner per seed (integers >= 0).
        episodes, steps: the budget of every run (exactly one), as ``learn()``.
        reset_options: as ``learn()``'s (only ``"init"``), given to every episode's reset.
        progress_bar: a progress bar over the budget.
        record: what to record while learning, besides the learners (one of :data:`RECORDS`):
            None, nothing; ``"returns"``, each run's team return of every finished episode;
            ``"steps"``, every step each run took.
        hyperparameters: the learner's keyword arguments (``share``, ``gamma``, ``exploration``,
            ...), the same for every seed.

    Returns:
        The learners, in the order of ``seeds``; with a ``record``, ``(learners, recorded)``:

        - ``"returns"``: an array ``[len(seeds), finished episodes]`` whose row ``i`` is bit for
          bit what a ``CurveRecorder`` given to seed ``i``'s separate ``learn()`` records as
          ``episode_return`` (an episode cut short by a step budget is not counted);
        - ``"steps"``: ``{"reward", "clicks", "fallen"}`` arrays ``[len(seeds), steps]`` whose
          row ``i`` is seed ``i``'s separate run's step rewards (fall penalty included), clicks
          walked and falls (``StepOutcome``'s), in the order it took them.

    Raises:
        ValueError: a bad argument (named), or an env whose episodes may end early
            (``terminate_on_fall=True``).
    """
    record = check.optional_choice("record", record, RECORDS)
    learners, source = _learn(
        learner,
        env,
        seeds,
        episodes,
        steps,
        reset_options,
        progress_bar,
        hyperparameters,
        record_steps=record == "steps",
    )
    if record == "returns":
        return learners, source.team_returns(len(learners[0].layout.agents))
    if record == "steps":
        return learners, _steps(source, len(learners))
    return learners


def batchable(learner: Any, env: Any) -> bool:
    """Whether :func:`learn_seeds` batches ``learner`` on ``env`` (as it takes them), by the checks
    it makes: a tabular learner, and a :class:`HexapodParallelEnv` (of any backend) whose
    episodes all last ``max_cycles`` steps (``terminate_on_fall=False``).

    Any other learner or env object is simply not batched; a bad preset name or bad env options
    raise ValueError, as in ``learn_seeds``.
    """
    if _learner_problem(learner) is not None:
        return False
    if not isinstance(env, (str, Mapping)) and not _steps_as_the_package_does(env):
        return False
    return _unequal_episode_lengths(_parallel_env(env).config) is None


def _learn(
    learner: Any,
    env: Any,
    seeds: Any,
    episodes: int | None,
    steps: int | None,
    reset_options: Any,
    progress_bar: bool,
    hyperparameters: dict[str, Any],
    record_steps: bool,
) -> tuple[list[TabularLearner], RobotRuns]:
    """Check every argument, then learn: the learners and the episodes they learned on."""
    cls = _learner_class(learner)
    budget = Budget.of(episodes, steps, "learn_seeds")
    seeds = check.seeds("seeds", seeds)
    if "seed" in hyperparameters:
        raise ValueError("seed: give the seeds as `seeds`, not as a hyperparameter")
    parallel = _parallel_env(env)
    problem = _unequal_episode_lengths(parallel.config)
    if problem is not None:
        raise ValueError(problem)
    callback = callback_of(None, progress_bar)
    init = _init(parallel.model, reset_options)
    first = cls(parallel, seed=seeds[0], **hyperparameters)
    learners = [first] + [first.reseeded(seed) for seed in seeds[1:]]
    robots = parallel.make_robots(len(learners))
    source = RobotRuns(robots, parallel.max_cycles, init, record_steps)
    learn_runs(Runs(learners), source, budget, callback)
    source.check_idle()
    return learners, source


def _steps(source: RobotRuns, n_runs: int) -> dict[str, np.ndarray]:
    """Return ``{"reward", "clicks", "fallen"}`` arrays ``[n_runs, steps]`` of every step
    ``source`` recorded."""
    columns = zip(*source.outcomes, strict=True) if source.outcomes else ([], [], [])
    return {
        key: np.stack(column, 1) if len(column) else np.empty((n_runs, 0))
        for key, column in zip(("reward", "clicks", "fallen"), columns, strict=True)
    }


def _learner_problem(learner: Any) -> str | None:
    """Why ``learner`` is not batched (a ValueError's message), or None."""
    from agents.registry import LEARNERS

    if isinstance(learner, str):
        if learner not in LEARNERS:
            return f"learner: expected a learner name from {sorted(LEARNERS)}, got {learner!r}"
        learner = LEARNERS[learner]
    if isinstance(learner, type) and issubclass(learner, TabularLearner):
        return None
    return (
        f"learner: expected a TabularLearner subclass or its registered name, got {learner!r}; "
        "other learners do not update row by row, so they are not batched over seeds"
    )


def _learner_class(learner: Any) -> type[TabularLearner]:
    from agents.registry import LEARNERS

    problem = _learner_problem(learner)
    if problem is not None:
        raise ValueError(problem)
    return LEARNERS[learner] if isinstance(learner, str) else learner


def _parallel_env(env: Any) -> HexapodParallelEnv:
    """The env of the separate runs: ``env`` itself, or made from a preset name or keywords."""
    if _steps_as_the_package_does(env):
        return env
    if isinstance(env, str):
        if env not in PRESETS:
            raise ValueError(f"env: expected a preset name from {sorted(PRESETS)}, got {env!r}")
        preset = PRESETS[env]
        return HexapodParallelEnv(**{**preset.kwargs, "max_cycles": preset.max_cycles})
    if isinstance(env, Mapping):
        return HexapodParallelEnv(**env)
    raise ValueError(
        "env: expected a preset name, a dict of HexapodParallelEnv arguments or a "
        f"HexapodParallelEnv, got {env!r}"
    )


def _steps_as_the_package_does(env: Any) -> bool:
    """Whether ``env`` is a :class:`HexapodParallelEnv` that resets and steps as the class does
    (a subclass may only choose its backend), so that its robots stepped in a batch are it."""
    cls = type(env)
    return isinstance(env, HexapodParallelEnv) and all(
        getattr(cls, name) is getattr(HexapodParallelEnv, name) for name in ("reset", "step")
    )


def _unequal_episode_lengths(config: HexapodConfig) -> str | None:
    """Why episodes would last unequal numbers of steps under ``config`` (``terminate_on_fall``),
    which batched runs cannot follow (a ValueError's message), or None."""
    if config.terminate_on_fall:
        return (
            "terminate_on_fall: learn_seeds needs terminate_on_fall=False (episodes would end at "
            "different steps for different seeds), got True"
        )
    return None


def _init(model: HexapodModel, reset_options: Any) -> Any:
    """What every episode's reset passes the robots, as the env resets with ``reset_options``:
    None (the configured start), ``"random"`` or the initial zones."""
    return reset_init(reset_options, model, "reset_options")
