"""What an experiment of ``hexapod reproduce`` is: one module, its budgets, its jobs, its section.

An experiment is a module of :mod:`benchmarks.reproduce.experiments` that defines:

- ``ID``: a short identifier (``"figure3"``, ``"baselines"``): its key in results.json, in
  ``needs`` and on the command line (``hexapod reproduce --with ID`` for an opt-in one);
- ``TITLE``: the heading of its section of the report;
- ``Budget``: a frozen dataclass of everything it spends (seeds, steps, generations...), a
  docstring under each field, and ``BUDGETS = {"full": ..., "quick": ..., "smoke": ...}``;
- ``NEEDS``: the ids of the experiments whose sections its ``finish`` reads (default ``()``);
- ``OPT_IN``: true if it runs only when asked for (default false);
- ``jobs(context) -> list[Job]``: its units of work, each a top-level function on plain
  arguments (:class:`benchmarks.reproduce.jobs.Job`), run on the reproduction's pool;
- ``finish(results, context, finished) -> Section``: its tables, figures and report section from
  its jobs' results (in the jobs' order) and ``finished``, the :class:`Section` s of the
  experiments it needs, by id.

Its section's ``markdown`` may hold further ``##`` sections of its own after its body (Figure 3
goes on past the paper's bound). The report's config records every experiment's budget as run.

Adding an experiment is writing that module and adding it to the list of experiments
(:data:`benchmarks.reproduce.experiments.EXPERIMENTS`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any


@dataclass(frozen=True)
class Context:
    """What every experiment of one reproduction is given.

    Attributes:
        out: the output folder; an experiment writes its files there.
        seed: the seed everything random derives from (an experiment uses ``seed, seed + 1, ...``).
        seeds: seeds per learner where the user set them (``--n-seeds``), else ``None``.
        effort: ``"full"``, ``"quick"`` or ``"smoke"``.
        budget: the experiment's own ``Budget`` at that effort.
        learners: the learners the baselines run besides the package's own (``--algo``).
    """

    out: Path
    seed: int
    seeds: int | None
    effort: str
    budget: Any
    learners: tuple[str, ...] = ()


@dataclass(frozen=True)
class Claim:
    """One row of the report's claims table: what is claimed, the paper's figure, ours."""

    what: str
    paper: str
    here: str


@dataclass(frozen=True)
class Section:
    """What an experiment makes of its results.

    Attributes:
        id: the experiment's ``ID``.
        title: the section's heading.
        markdown: the section's body in the report (without its heading).
        results: its headline numbers, JSON-safe (finite floats, ints, strings, lists, dicts; a
            dict, or a list of rows): results.json holds them under ``id``; the experiments that
            need it read them here.
        files: the files it wrote, relative to ``context.out``.
        claims: its rows of the claims table, in order.
        data: what the experiments that need it read besides ``results`` (rows, texts, tables);
            plain data, not written to results.json.
    """

    id: str
    title: str
    markdown: str
    results: Any
    files: list[str] = field(default_factory=list)
    claims: list[Claim] = field(default_factory=list)
    data: dict[str, Any] = field(default_factory=dict)

    @property
    def text(self) -> str:
        """The section as the report prints it: its heading, then its body."""
        return f"## {self.title}\n\n{self.markdown}"


def without(value: Any, keys: tuple[str, ...]) -> Any:
    """Return ``value`` with the dict entries named ``keys`` left out, at every depth (the texts of
    a job's result that belong in the report, not in results.json)."""
    if isinstance(value, dict):
        return {k: without(v, keys) for k, v in value.items() if k not in keys}
    if isinstance(value, list):
        return [without(v, keys) for v in value]
    return value
