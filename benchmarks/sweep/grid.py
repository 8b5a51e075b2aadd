"""The experiment of a sweep and its grid: every learner x every env variant x every seed.

:class:`Sweep` is the one dataclass of arguments (CleanRL style: a docstring under each field,
which is also the ``--help`` of the ``hexapod sweep`` flag of that name). It is filled from its
defaults, then a TOML file, then the command-line flags, and validated as a whole.
:func:`expand` turns it into :class:`RunSpec` s, one per run; a run's key is the hash of its whole
spec, so that a results file knows which runs it already holds.
"""

from __future__ import annotations

import ast
import hashlib
import inspect
import itertools
import json
import textwrap
from dataclasses import dataclass, field, fields
from functools import cache
from numbers import Integral
from pathlib import Path
from typing import Any

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib

from benchmarks.sweep.plugins import BUDGETS, budget_keywords, env_id, resolve_learner

SPEC_VERSION = 1
"""Bumped whenever what a run does for a given spec changes, so that old rows are not reused."""


@dataclass
class Sweep:
    """A benchmark sweep: every learner x every env variant x every seed, one run each."""

    algos: list[str] = field(default_factory=lambda: ["cooperative_q"])
    """Learners: names in agents.registry.LEARNERS, or 'module:Class' for any learner with the
    same surface (the module must be importable)."""
    env: str = "Kafka"
    """The environment: a preset (Kafka, Cruse, HexapodGait), a PettingZoo id
    ('hexapod_envs/Kafka-v0'), or 'module:id' to import a module that registers the id."""
    vary: dict[str, list[Any]] = field(default_factory=dict)
    """Env options (any keyword of the env, e.g. zones, coupling, p_fail, faults, max_cycles):
    option -> values. The env variants are the product of the value lists; one value just fixes
    the option."""
    seed: int = 0
    """The first seed; the runs use seeds seed, seed+1, ..., seed+n_seeds-1."""
    n_seeds: int = 1
    """Seeds per (learner, variant)."""
    episodes: int | None = None
    """Training budget in episodes, for learners whose learn() takes episodes=."""
    steps: int | None = None
    """Training budget in env steps, for learners whose learn() takes steps=."""
    generations: int | None = None
    """Training budget in generations, for learners whose learn() takes generations= (the GA)."""
    learner_options: dict[str, dict[str, Any]] = field(default_factory=dict)
    """Keyword arguments of a learner's constructor: learner -> {option: value}."""
    eval_steps: int = 1000
    """Steps of each long greedy rollout that measures the controller's average speed."""
    eval_rollouts: int = 4
    """Greedy rollouts whose speeds are averaged (from seeded resets: they differ when the env's
    init is random)."""
    curve_points: int = 50
    """The learning curve is kept as at most this many points (means over equal bins)."""

    def validate(self) -> Sweep:
        """Raise ``ValueError`` naming the first bad field; return self."""
        if not isinstance(self.algos, list) or not self.algos:
            raise ValueError(f"algos: expected a non-empty list of learners, got {self.algos!r}")
        for algo in self.algos:
            _check(isinstance(algo, str) and algo, "algos", algo, "learner names")
        if len(set(self.algos)) != len(self.algos):
            raise ValueError(f"algos: a learner is listed twice in {self.algos}")
        _check(isinstance(self.env, str) and self.env, "env", self.env, "an env id or preset")
        _check(isinstance(self.vary, dict), "vary", self.vary, "a table option -> values")
        for option, values in self.vary.items():
            if not isinstance(values, list) or not values:
                raise ValueError(
                    f"vary.{option}: expected a non-empty list of values, got {values!r}"
                )
            canon = [_canonical(v, f"vary.{option}") for v in values]
            if len(set(canon)) != len(canon):
                raise ValueError(f"vary.{option}: a value is listed twice in {values!r}")
        _check(_is_int(self.seed) and self.seed >= 0, "seed", self.seed, "an integer >= 0")
        for name in ("n_seeds", "eval_steps", "eval_rollouts", "curve_points"):
            value = getattr(self, name)
            _check(_is_int(value) and value >= 1, name, value, "an integer >= 1")
        for name in BUDGETS:
            value = getattr(self, name)
            _check(value is None or (_is_int(value) and value >= 1), name, value, "an integer >= 1")
        if all(getattr(self, name) is None for name in BUDGETS):
            raise ValueError("budget: give at least one of episodes, steps, generations")
        _check(
            isinstance(self.learner_options, dict)
            and all(isinstance(v, dict) for v in self.learner_options.values()),
            "learner_options",
            self.learner_options,
            "a table learner -> {option: value}",
        )
        for algo, options in self.learner_options.items():
            _canonical(options, f"learner_options.{algo}")
        unused = sorted(set(self.learner_options) - set(self.algos))
        if unused:
            raise ValueError(
                f"learner_options: options for {unused}, which are not in algos {self.algos}"
            )
        return self

    @property
    def seeds(self) -> list[int]:
        return list(range(self.seed, self.seed + self.n_seeds))

    @property
    def budget(self) -> dict[str, int]:
        return {name: getattr(self, name) for name in BUDGETS if getattr(self, name) is not None}


def _is_int(value: Any) -> bool:
    return isinstance(value, Integral) and not isinstance(value, bool)


def _check(ok: Any, name: str, value: Any, expected: str) -> None:
    if not ok:
        raise ValueError(f"{name}: expected {expected}, got {value!r}")


def _canonical(value: Any, name: str = "value") -> str:
    """Canonical JSON (what run keys hash); a value JSON cannot hold is a ``ValueError``."""
    try:
        return json.dumps(value, sort_keys=True, separators=(",", ":"), allow_nan=False)
    except (TypeError, ValueError):
        raise ValueError(
            f"{name}: expected numbers, strings, booleans, lists or tables, got {value!r}"
        ) from None


@cache
def field_docs(cls: type = Sweep) -> dict[str, str]:
    """The docstring under each field of a dataclass, as one line (the flags' help)."""
    tree = ast.parse(textwrap.dedent(inspect.getsource(cls)))
    body = tree.body[0].body
    docs = {}
    for node, after in itertools.pairwise(body):
        if (
            isinstance(node, ast.AnnAssign)
            and isinstance(after, ast.Expr)
            and isinstance(after.value, ast.Constant)
            and isinstance(after.value.value, str)
        ):
            docs[node.target.id] = " ".join(after.value.value.split())
    return docs


def sweep_from(toml: dict[str, Any] | None = None, flags: dict[str, Any] | None = None) -> Sweep:
    """The sweep of the defaults, overridden by a TOML table, overridden by flags (each a dict
    field -> value; flags' ``vary`` and ``learner_options`` merge into the TOML's, key by key)."""
    names = [f.name for f in fields(Sweep)]
    merged: dict[str, Any] = {}
    for source, table in (("TOML", toml or {}), ("flags", flags or {})):
        unknown = sorted(set(table) - set(names))
        if unknown:
            raise ValueError(f"{source}: unknown key(s) {unknown}; the keys are {names}")
        for key, value in table.items():
            if key in ("vary", "learner_options") and isinstance(merged.get(key), dict):
                value = {**merged[key], **value} if isinstance(value, dict) else value
            merged[key] = value
    return Sweep(**merged).validate()


def read_toml(path: str | Path) -> dict[str, Any]:
    """The table of a TOML sweep file; ``ValueError`` (with the file name) when it is not one."""
    path = Path(path)
    try:
        with path.open("rb") as file:
            return tomllib.load(file)
    except FileNotFoundError:
        raise FileNotFoundError(f"{path}: no such file") from None
    except tomllib.TOMLDecodeError as error:
        raise ValueError(f"{path}: not valid TOML: {error}") from None


def parse_value(text: str) -> Any:
    """A command-line value: JSON when it parses (3, 0.1, true, {"L2": "stuck"}, [1, 2]), the
    bare string otherwise (sparse)."""
    try:
        return json.loads(text)
    except json.JSONDecodeError:
        return text


@dataclass(frozen=True)
class RunSpec:
    """Everything that determines one run; equal specs give equal results."""

    algo: str
    env: str
    env_options: dict[str, Any]
    learner_options: dict[str, Any]
    budget: dict[str, int]
    seed: int
    eval_steps: int
    eval_rollouts: int
    curve_points: int

    def to_dict(self) -> dict[str, Any]:
        return {
            "spec_version": SPEC_VERSION,
            **{f.name: getattr(self, f.name) for f in fields(self)},
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> RunSpec:
        return cls(**{f.name: data[f.name] for f in fields(cls)})

    @property
    def key(self) -> str:
        """The run's key: a hash of its whole spec (canonical JSON)."""
        return hashlib.sha256(_canonical(self.to_dict()).encode()).hexdigest()[:20]

    @property
    def name(self) -> str:
        """A readable name (CleanRL's env__algo__seed, with the variant's options)."""
        options = ",".join(f"{k}={_canonical(v)}" for k, v in self.env_options.items())
        return f"{self.env}[{options}]__{self.algo}__{self.seed}"


def variants(vary: dict[str, list[Any]]) -> list[dict[str, Any]]:
    """The product of the option value lists, options in sorted order."""
    options = sorted(vary)
    product = itertools.product(*(vary[o] for o in options))
    return [dict(zip(options, values, strict=True)) for values in product]


def expand(sweep: Sweep) -> list[RunSpec]:
    """The runs of a sweep, seeds outermost (so that an interrupted sweep has whole seeds done).

    Learner names and budgets are checked here: each learner gets the one budget its ``learn``
    takes among those given (episodes for the Q-learners, generations for the GA); none, or
    several, is a ``ValueError``.
    """
    sweep.validate()
    env = env_id(sweep.env)
    budgets = {}
    for algo in sweep.algos:
        accepted = budget_keywords(resolve_learner(algo))
        budgets[algo] = {k: v for k, v in sweep.budget.items() if k in accepted}
        if len(budgets[algo]) != 1:
            raise ValueError(
                f"budget: learner {algo!r} takes one of {sorted(accepted) or 'no budget'} in "
                f"learn(); the sweep gives {sorted(sweep.budget)}"
            )
    return [
        RunSpec(
            algo=algo,
            env=env,
            env_options=options,
            learner_options=dict(sorted(sweep.learner_options.get(algo, {}).items())),
            budget=budgets[algo],
            seed=seed,
            eval_steps=sweep.eval_steps,
            eval_rollouts=sweep.eval_rollouts,
            curve_points=sweep.curve_points,
        )
        for seed in sweep.seeds
        for options in variants(sweep.vary)
        for algo in sweep.algos
    ]
