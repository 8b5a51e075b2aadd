"""The experiment of a sweep and its runs: every learner setting x every env variant x every seed.

:class:`Sweep` is the one dataclass of arguments (CleanRL style: a docstring under each field,
which is also the ``--help`` of the ``hexapod sweep`` flag of that name). It is filled from its
defaults, then a TOML file, then the command-line flags, and validated as a whole.
:func:`expand` gives its :class:`Runs`: the :class:`RunSpec` of every run, generated one at a time
(a sweep of ten million seeds holds none of them all at once). A run's key is the hash of its
whole spec, so that a results file knows which runs it already holds; a spec's learner options
are the learner's resolved hyperparameters (:func:`~benchmarks.sweep.plugins.resolved_options`:
defaults filled in, numbers of the parameter's type), so that one run has one key however its
options were spelled.
"""

from __future__ import annotations

import hashlib
import itertools
import json
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field, fields
from functools import cached_property
from math import prod
from pathlib import Path
from typing import Any

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib

from benchmarks.sweep.plugins import (
    BUDGET_KEYWORDS,
    budget_keywords,
    env_id,
    resolve_learner,
    resolved_options,
)
from hexapod_envs import validation as check
from hexapod_envs.files import regular_file

SPEC_VERSION = 2
"""Bumped whenever what a run does for a given spec changes, so that old rows are not reused (2:
learner options resolved, defaults filled in)."""

EVERY_LEARNER = "*"
"""The learner key of options that flags give without naming a learner: they apply to every
learner of the sweep."""


@dataclass
class Sweep:
    """A benchmark sweep: every learner setting x every env variant x every seed, one run each."""

    algos: list[str] = field(default_factory=lambda: ["cooperative_q"])
    """Learners: names in agents.registry.LEARNERS, or 'module:Class' for any learner with the
    same surface (the module is imported: its code runs)."""
    env: str = "Kafka"
    """The environment: a preset (Kafka, Cruse, HexapodGait), its MuJoCo body (KafkaPhysics,
    CrusePhysics, HexapodGaitPhysics), a PettingZoo id ('hexapod_envs/Kafka-v0'), or 'module:id'
    to import a module (running its code) that registers the id."""
    vary: dict[str, list[Any]] = field(default_factory=dict)
    """Env options (any keyword of the env, e.g. zones, coupling, p_fail, faults, max_cycles):
    option -> values. The env variants are the product of the value lists (and of the zipped
    tables); one value just fixes the option."""
    zipped: list[dict[str, list[Any]]] = field(default_factory=list)
    """Env options that vary together: tables option -> values whose lists have one length, the
    i-th values of a table making one variant (e.g. n_pairs = [2, 3] with init = ["BCBC",
    "BCBCBC"]); each table is one factor of the product."""
    seed: int = 0
    """The first seed; the runs use seeds seed, seed+1, ..., seed+n_seeds-1."""
    n_seeds: int = 1
    """Seeds per (learner setting, variant)."""
    episodes: int | None = None
    """Training budget in episodes, for learners whose learn() takes episodes=."""
    steps: int | None = None
    """Training budget in env steps, for learners whose learn() takes steps=."""
    generations: int | None = None
    """Training budget in generations, for learners whose learn() takes generations= (the GA)."""
    learner_options: dict[str, dict[str, Any]] = field(default_factory=dict)
    """Keyword arguments of a learner's constructor: learner -> {option: value}."""
    grid: dict[str, dict[str, list[Any]]] = field(default_factory=dict)
    """Learner options to sweep: learner -> {option: values}; each learner's settings are the
    product of its value lists (with its fixed learner_options)."""
    eval_steps: int = 1000
    """Steps of each long greedy rollout that measures the controller's average speed."""
    eval_rollouts: int = 4
    """Greedy rollouts whose speeds are averaged (from seeded resets: they differ when the env's
    init is random)."""
    curve_points: int = 50
    """The learning curve is kept as at most this many points (means over equal bins)."""

    def validate(self) -> Sweep:
        """Raise ``ValueError`` naming the first bad field; return self."""
        for algo in check.nonempty_list("algos", self.algos):
            check.text("algos", algo)
        if len(set(self.algos)) != len(self.algos):
            raise ValueError(f"algos: a learner is listed twice in {self.algos}")
        check.text("env", self.env)
        for option, values in check.mapping("vary", self.vary).items():
            _distinct_values(f"vary.{option}", values)
        if not isinstance(self.zipped, list):
            raise ValueError(f"zipped: expected a list of tables, got {self.zipped!r}")
        for i, table in enumerate(self.zipped):
            _zipped_rows(f"zipped[{i}]", table)
        _one_factor_each(self.vary, self.zipped)
        check.integer("seed", self.seed, 0)
        for name in ("n_seeds", "eval_steps", "eval_rollouts", "curve_points"):
            check.integer(name, getattr(self, name), 1)
        for name in BUDGET_KEYWORDS:
            check.optional_integer(name, getattr(self, name), 1)
        if all(getattr(self, name) is None for name in BUDGET_KEYWORDS):
            raise ValueError("budget: give at least one of episodes, steps, generations")
        for algo, options in check.mapping("learner_options", self.learner_options).items():
            name = f"learner_options.{algo}"
            _canonical(check.mapping(name, options), name)
        for algo, options in check.mapping("grid", self.grid).items():
            for option, values in check.mapping(f"grid.{algo}", options).items():
                _distinct_values(f"grid.{algo}.{option}", values)
            both = sorted(set(options) & set(self.learner_options.get(algo, {})))
            if both:
                raise ValueError(f"grid.{algo}: {both} also in learner_options.{algo}: give one")
        for table in ("learner_options", "grid"):
            unused = sorted(set(getattr(self, table)) - set(self.algos))
            if unused:
                raise ValueError(
                    f"{table}: options for {unused}, which are not in algos {self.algos}"
                )
        return self

    @property
    def seeds(self) -> range:
        return range(self.seed, self.seed + self.n_seeds)

    @property
    def budget(self) -> dict[str, int]:
        return {
            name: getattr(self, name) for name in BUDGET_KEYWORDS if getattr(self, name) is not None
        }


def _canonical(value: Any, name: str = "value") -> str:
    """Canonical JSON (what run keys hash); a value JSON cannot hold is a ``ValueError``."""
    try:
        return json.dumps(value, sort_keys=True, separators=(",", ":"), allow_nan=False)
    except (TypeError, ValueError):
        raise ValueError(
            f"{name}: expected numbers, strings, booleans, lists or tables, got {value!r}"
        ) from None


def _distinct_values(name: str, values: Any) -> None:
    """Raise ``ValueError`` naming ``name`` unless ``values`` is a non-empty list of distinct
    values that JSON holds."""
    canon = [_canonical(v, name) for v in check.nonempty_list(name, values)]
    if len(set(canon)) != len(canon):
        raise ValueError(f"{name}: a value is listed twice in {values!r}")


def _zipped_rows(name: str, table: Any) -> None:
    """A zipped table: option -> values, every list of one length, no variant twice."""
    table = check.mapping(name, table)
    if not table:
        raise ValueError(f"{name}: expected a table of options -> values, got an empty one")
    lengths = {
        option: len(check.nonempty_list(f"{name}.{option}", v)) for option, v in table.items()
    }
    if len(set(lengths.values())) != 1:
        raise ValueError(f"{name}: the value lists differ in length: {lengths}")
    rows = [_canonical(row, name) for row in zip(*table.values(), strict=True)]
    if len(set(rows)) != len(rows):
        raise ValueError(f"{name}: a variant is listed twice in {table!r}")


def _one_factor_each(vary: dict[str, list], zipped: list[dict[str, list]]) -> None:
    seen: dict[str, str] = {option: "vary" for option in vary}
    for i, table in enumerate(zipped):
        for option in table:
            if option in seen:
                raise ValueError(f"zipped[{i}].{option}: also in {seen[option]}: give it once")
            seen[option] = f"zipped[{i}]"


def sweep_from(toml: dict[str, Any] | None = None, flags: dict[str, Any] | None = None) -> Sweep:
    """Return the sweep of the defaults, overridden by a TOML table, overridden by flags (each a
    dict field -> value).

    Flags add to the TOML's tables rather than replace them: ``vary`` option by option, ``zipped``
    table by table, ``learner_options`` and ``grid`` learner by learner and option by option (an
    option a flag sets, fixed or swept, replaces the TOML's). Flags' ``learner_options`` and
    ``grid`` may be keyed :data:`EVERY_LEARNER`: every learner of the sweep.
    """
    names = [f.name for f in fields(Sweep)]
    toml, flags = toml or {}, flags or {}
    for source, table in (("TOML", toml), ("flags", flags)):
        check.keys(source, check.mapping(source, table), names)
    merged = {k: v for source in (toml, flags) for k, v in source.items() if k not in _TABLES}
    merged["vary"] = {**_table(toml, "vary"), **_table(flags, "vary")}
    merged["zipped"] = [*_list(toml, "zipped"), *_list(flags, "zipped")]
    learners = {key: _learner_tables(toml, key) for key in ("learner_options", "grid")}
    for key, other in (("learner_options", "grid"), ("grid", "learner_options")):
        for algo, options in _learner_tables(flags, key).items():
            for learner in merged.get("algos", Sweep().algos) if algo == EVERY_LEARNER else [algo]:
                table = learners[key].setdefault(learner, {})
                for option, value in options.items():
                    learners[other].get(learner, {}).pop(option, None)
                    table[option] = value
    return Sweep(**merged, **learners).validate()


_TABLES = ("vary", "zipped", "learner_options", "grid")


def _table(source: dict[str, Any], key: str) -> dict[str, Any]:
    return check.mapping(key, source.get(key, {}))


def _learner_tables(source: dict[str, Any], key: str) -> dict[str, dict[str, Any]]:
    """A copy of the table learner -> {option: value} ``source[key]``."""
    return {a: check.mapping(f"{key}.{a}", o) for a, o in _table(source, key).items()}


def _list(source: dict[str, Any], key: str) -> list[Any]:
    value = source.get(key, [])
    if not isinstance(value, list):
        raise ValueError(f"{key}: expected a list of tables, got {value!r}")
    return value


MAX_TOML_BYTES = 2**24
"""The largest sweep file read (16 MiB); a larger one is refused."""


def read_toml(path: str | Path) -> dict[str, Any]:
    """Return the table of a TOML sweep file; ``ValueError`` (with the file name) when it is not
    one."""
    path = Path(path)
    try:
        with regular_file(path, "a TOML sweep file", MAX_TOML_BYTES).open("rb") as file:
            return tomllib.load(file)
    except FileNotFoundError:
        raise FileNotFoundError(f"{path}: no such file") from None
    except IsADirectoryError:
        raise IsADirectoryError(f"{path}: is a directory, expected a TOML sweep file") from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as error:
        raise ValueError(f"{path}: not valid TOML: {error}") from None


def parse_value(text: str) -> Any:
    """Return a command-line value: JSON when it parses (3, 0.1, true, {"L2": "stuck"}, [1, 2]), the
    bare string otherwise (sparse)."""
    try:
        return json.loads(text)
    except json.JSONDecodeError:
        return text


@dataclass(frozen=True)
class RunSpec:
    """Everything that determines one run; equal specs give equal results. Made only valid: a bad
    field is a ``ValueError`` naming it."""

    algo: str
    env: str
    env_options: dict[str, Any]
    learner_options: dict[str, Any]
    budget: dict[str, int]
    seed: int
    eval_steps: int
    eval_rollouts: int
    curve_points: int

    def __post_init__(self) -> None:
        check.text("algo", self.algo)
        check.text("env", self.env)
        check.mapping("env_options", self.env_options)
        check.mapping("learner_options", self.learner_options)
        for unit, total in check.keys("budget", self.budget, BUDGET_KEYWORDS).items():
            check.integer(f"budget.{unit}", total, 1)
        if not self.budget:
            raise ValueError(f"budget: expected one of {list(BUDGET_KEYWORDS)}, got none")
        check.integer("seed", self.seed, 0)
        for name in ("eval_steps", "eval_rollouts", "curve_points"):
            check.integer(name, getattr(self, name), 1)

    def to_dict(self) -> dict[str, Any]:
        return {
            "spec_version": SPEC_VERSION,
            **{f.name: getattr(self, f.name) for f in fields(self)},
        }

    @classmethod
    def from_dict(cls, data: Any) -> RunSpec:
        """Return the spec of :meth:`to_dict`'s dict (of this :data:`SPEC_VERSION` only);
        ``ValueError`` naming the field (``spec.<field>``) that is missing or bad."""
        data = check.mapping("spec", data)
        if data.get("spec_version") != SPEC_VERSION:
            raise ValueError(
                f"spec.spec_version: {data.get('spec_version')!r} is not this version's "
                f"({SPEC_VERSION}): the row is of another hexapod-gaits, its run is not reused"
            )
        missing = [f.name for f in fields(cls) if f.name not in data]
        if missing:
            raise ValueError(f"spec: missing field(s) {missing}")
        try:
            return cls(**{f.name: data[f.name] for f in fields(cls)})
        except ValueError as error:
            raise ValueError(f"spec.{error}") from None

    @cached_property
    def key(self) -> str:
        """The run's key: a hash of its whole spec (canonical JSON); computed once (a spec's fields
        are not changed after it is made)."""
        return hashlib.sha256(_canonical(self.to_dict()).encode()).hexdigest()[:20]

    @property
    def name(self) -> str:
        """A readable name (CleanRL's env__algo__seed, with the variant's and the learner's
        options)."""
        options = ",".join(f"{k}={_canonical(v)}" for k, v in self.env_options.items())
        learner = ",".join(f"{k}={_canonical(v)}" for k, v in self.learner_options.items())
        algo = f"{self.algo}[{learner}]" if learner else self.algo
        return f"{self.env}[{options}]__{algo}__{self.seed}"


@dataclass(frozen=True)
class _Factor:
    """Options that take their values together: one row of values per setting."""

    options: tuple[str, ...]
    rows: tuple[tuple[Any, ...], ...]

    @classmethod
    def product_of(cls, tables: list[dict[str, list[Any]]]) -> list[_Factor]:
        """Return the factors of option tables, a factor per zipped table (a table of one option per
        swept option), in the order of their first option's name."""
        factors = [cls(tuple(t), tuple(zip(*t.values(), strict=True))) for t in tables]
        return sorted(factors, key=lambda f: min(f.options))

    @property
    def canonical_rows(self) -> set[str]:
        return {_canonical(list(row)) for row in self.rows}


class _Settings:
    """The settings of one table of options: fixed options and a product of factors."""

    def __init__(self, fixed: dict[str, Any], factors: list[_Factor]) -> None:
        self.fixed = fixed
        self.factors = factors
        self._rows = [f.canonical_rows for f in factors]
        self._names = set(fixed).union(*(f.options for f in factors))

    def __len__(self) -> int:
        return prod(len(f.rows) for f in self.factors)

    def __iter__(self) -> Iterator[dict[str, Any]]:
        for rows in itertools.product(*(f.rows for f in self.factors)):
            yield self._setting(rows)

    def one_change_each(self) -> Iterator[dict[str, Any]]:
        """Yield the first setting, then for every factor each of its other rows in the first
        setting: every value appears, in ``1 + sum(rows - 1)`` settings rather than the product."""
        first = [f.rows[0] for f in self.factors]
        yield self._setting(first)
        for i, factor in enumerate(self.factors):
            for row in factor.rows[1:]:
                yield self._setting([*first[:i], row, *first[i + 1 :]])

    def _setting(self, rows: Sequence[tuple[Any, ...]]) -> dict[str, Any]:
        options = dict(self.fixed)
        for factor, row in zip(self.factors, rows, strict=True):
            options.update(zip(factor.options, row, strict=True))
        return dict(sorted(options.items()))

    def __contains__(self, options: dict[str, Any]) -> bool:
        if set(options) != self._names:
            return False
        if any(_canonical(options[k]) != _canonical(v) for k, v in self.fixed.items()):
            return False
        return all(
            _canonical([options[o] for o in factor.options]) in rows
            for factor, rows in zip(self.factors, self._rows, strict=True)
        )


class Runs:
    """The runs of a sweep, made one at a time as they are iterated, seeds outermost (so that an
    interrupted sweep has whole seeds done), then env variants, then learners, then each learner's
    settings. ``len`` and ``in`` (is this spec one of the runs?) need no iteration.

    Learner names and budgets are checked when it is made: each learner gets the one budget its
    ``learn`` takes among those given (episodes for the Q-learners, generations for the GA); none,
    or several, is a ``ValueError``.
    """

    def __init__(self, sweep: Sweep) -> None:
        self.sweep = sweep.validate()
        self.env = env_id(sweep.env)
        self.budgets: dict[str, dict[str, int]] = {}
        self._classes = {algo: resolve_learner(algo) for algo in sweep.algos}
        self._resolved: dict[str, set[str]] = {}
        for algo in sweep.algos:
            accepted = budget_keywords(self._classes[algo])
            self.budgets[algo] = {k: v for k, v in sweep.budget.items() if k in accepted}
            if len(self.budgets[algo]) != 1:
                raise ValueError(
                    f"budget: learner {algo!r} takes one of {sorted(accepted) or 'no budget'} in "
                    f"learn(); the sweep gives {sorted(sweep.budget)}"
                )
        self.variants = _Settings(
            {}, _Factor.product_of([{o: v} for o, v in sweep.vary.items()] + sweep.zipped)
        )
        self.settings = {
            algo: _Settings(
                sweep.learner_options.get(algo, {}),
                _Factor.product_of([{o: v} for o, v in sweep.grid.get(algo, {}).items()]),
            )
            for algo in sweep.algos
        }

    def __len__(self) -> int:
        per_variant = sum(len(s) for s in self.settings.values())
        return self.sweep.n_seeds * len(self.variants) * per_variant

    def __iter__(self) -> Iterator[RunSpec]:
        settings = [(algo, self.resolved(algo, o)) for algo, o in self.learner_settings()]
        for seed in self.sweep.seeds:
            for env_options in self.variants:
                for algo, learner_options in settings:
                    yield self._spec(algo, env_options, learner_options, seed)

    def resolved(self, algo: str, options: dict[str, Any]) -> dict[str, Any]:
        """Return a learner setting as its runs' specs hold it (:func:`resolved_options`)."""
        return resolved_options(self._classes[algo], options)

    def learner_settings(self) -> Iterator[tuple[str, dict[str, Any]]]:
        """Yield every (learner, learner options) of the sweep, once."""
        for algo, settings in self.settings.items():
            for options in settings:
                yield algo, options

    def _spec(self, algo: str, env_options: dict, learner_options: dict, seed: int) -> RunSpec:
        """The run of a variant, a resolved learner setting and a seed."""
        sweep = self.sweep
        return RunSpec(
            algo=algo,
            env=self.env,
            env_options=env_options,
            learner_options=learner_options,
            budget=self.budgets[algo],
            seed=seed,
            eval_steps=sweep.eval_steps,
            eval_rollouts=sweep.eval_rollouts,
            curve_points=sweep.curve_points,
        )

    def __contains__(self, spec: RunSpec) -> bool:
        sweep = self.sweep
        return (
            spec.algo in self.settings
            and spec.env == self.env
            and spec.seed in sweep.seeds
            and spec.budget == self.budgets[spec.algo]
            and (spec.eval_steps, spec.eval_rollouts, spec.curve_points)
            == (sweep.eval_steps, sweep.eval_rollouts, sweep.curve_points)
            and spec.env_options in self.variants
            and _canonical(spec.learner_options) in self._resolved_settings(spec.algo)
        )

    def _resolved_settings(self, algo: str) -> set[str]:
        """The canonical JSON of every resolved setting of ``algo`` (made once, on first use)."""
        if algo not in self._resolved:
            self._resolved[algo] = {
                _canonical(self.resolved(algo, options)) for options in self.settings[algo]
            }
        return self._resolved[algo]


def expand(sweep: Sweep) -> Runs:
    """Return the runs of a sweep (see :class:`Runs`)."""
    return Runs(sweep)
