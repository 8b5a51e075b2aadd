"""The results file of a sweep: append-only JSON Lines, one row per completed run.

A run that raised has a failure row instead (:func:`make_failure_row`: its spec and the error, no
metrics): the sweep goes on with the others, a re-run skips it unless told to retry it (a success
row after it then completes the run), and the report lists it.

A row is written whole, with one ``write`` of the line and its newline, then ``fsync``: a run is
in the file once its row is complete, and never before. A process killed mid-write leaves at most
a torn last line without its newline; readers ignore it, and the next writer cuts it off before
appending (that run had not completed, so it runs again). Each row carries its run's key (the hash
of its spec), which is how a resumed sweep skips the runs that are done, and the writer refuses a
key it already holds, so no run is ever recorded twice. One writer at a time holds an exclusive
lock on the file.

Every row is checked when it is read (its spec, metrics, curve and timing): a complete line that
is not a row (blank, garbled, a field missing or of the wrong type) is a :class:`BadRow` naming
the file and the line, or, where the reader is told to skip bad rows, left out and listed.
"""

from __future__ import annotations

import fcntl
import json
import os
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from benchmarks.sweep.grid import RunSpec
from hexapod_envs import validation as check
from hexapod_envs.files import MAX_JSON_BYTES, parse_json, regular_file

MAX_RESULTS_BYTES = 2**32
"""The largest results file read (4 GiB: millions of rows); a larger one is refused."""

ROW_FORMAT = "hexapod-gaits/sweep-result"
ROW_VERSION = 1


class BadRow(ValueError):
    """A complete line of a results file (or a run file) that is not a results row."""


def make_row(
    key: str, spec: dict, metrics: dict, curve: dict, timing: dict[str, float]
) -> dict[str, Any]:
    """Return a results row. ``timing`` (wall-clock seconds) is the one part that is not a function
    of the spec."""
    return {
        "format": ROW_FORMAT,
        "version": ROW_VERSION,
        "key": key,
        "spec": spec,
        "metrics": metrics,
        "curve": curve,
        "timing": timing,
    }


def make_failure_row(key: str, spec: dict, error: str, detail: str) -> dict[str, Any]:
    """Return the row of a run that raised: ``failed`` the error's line (``Type: message``),
    ``traceback`` the worker's traceback."""
    return {
        "format": ROW_FORMAT,
        "version": ROW_VERSION,
        "key": key,
        "spec": spec,
        "failed": error,
        "traceback": detail,
    }


def is_failure(row: dict[str, Any]) -> bool:
    """Whether a (checked) row is a failure row (:func:`make_failure_row`)."""
    return "failed" in row


def check_row(row: Any) -> dict[str, Any]:
    """Return ``row`` if it is a results row (or a failure row) of this format and version whose
    every part has its type (what the report and a resumed sweep read); else a ``ValueError`` saying
    what is wrong."""
    _checked_spec(row)
    return row


def _checked_spec(row: Any) -> RunSpec:
    """:func:`check_row`'s checks; the row's spec."""
    header = (row.get("format"), row.get("version")) if isinstance(row, dict) else None
    if header != (ROW_FORMAT, ROW_VERSION):
        raise ValueError(f"not of format {ROW_FORMAT!r} version {ROW_VERSION}")
    if "failed" in row:
        check.text("failed", row["failed"])
        if not isinstance(row.get("traceback"), str):
            raise ValueError(f"traceback: expected a string, got {row.get('traceback')!r:.60}")
    key = check.text("key", row.get("key"))
    spec = RunSpec.from_dict(row.get("spec"))
    if key != spec.key:
        raise ValueError(
            f"key: {key} is not the hash of the row's spec ({spec.key}): the spec or the key was "
            "edited"
        )
    if "failed" in row:
        return spec
    for name, value in check.mapping("metrics", row.get("metrics")).items():
        if value is not None:
            check.number(f"metrics.{name}", value)
    curve = check.mapping("curve", row.get("curve"))
    for name in ("x_label", "y_label"):
        check.text(f"curve.{name}", curve.get(name))
    points = [curve.get("x"), curve.get("y")]
    for name, values in zip(("x", "y"), points, strict=True):
        if not isinstance(values, list):
            raise ValueError(f"curve.{name}: expected a list of numbers, got {values!r:.60}")
        for value in values:
            check.number(f"curve.{name}", value)
    if len(points[0]) != len(points[1]):
        raise ValueError(f"curve: {len(points[0])} x values but {len(points[1])} y values")
    for name, value in check.mapping("timing", row.get("timing")).items():
        check.number(f"timing.{name}", value, 0.0)
    return spec


def _parse(line: bytes) -> tuple[dict[str, Any], RunSpec]:
    """The row of one line and its spec; ``ValueError`` saying what is wrong."""
    if not line.strip():
        raise ValueError("a blank line")
    try:
        row = parse_json(line)
    except ValueError as error:  # not UTF-8 JSON, nested too deep, a number of too many digits
        raise ValueError(f"not JSON: {error}") from None
    return row, _checked_spec(row)


def read_rows(
    path: str | Path, skip_bad: bool = False, bad: list[str] | None = None
) -> list[dict[str, Any]]:
    """Return every complete row of a results file, failure rows too, in the order written (a torn
    last line, without its newline, is not a row yet and is ignored).

    Raises ``FileNotFoundError`` for a missing file and :class:`BadRow` naming the line for a
    complete line that is not a results row; with ``skip_bad`` such a line is left out and where
    and why is appended to ``bad``.
    """
    return [row for row, _ in _checked_rows(Path(path), _read_bytes(path), skip_bad, bad)]


def held_specs(
    path: str | Path,
    skip_bad: bool = False,
    bad: list[str] | None = None,
    data: bytes | None = None,
    failed: dict[str, RunSpec] | None = None,
) -> dict[str, RunSpec]:
    """Key -> spec of the runs a results file holds complete (of each key, its first row): which
    runs a resumed sweep skips; the runs recorded as failed and never completed go to ``failed``
    (when given). ``data``: the file's bytes, where the caller has read them; as
    :func:`read_rows` for a missing file and bad rows."""
    if data is None:
        data = _read_bytes(path)
    specs: dict[str, RunSpec] = {}
    failures: dict[str, RunSpec] = {}
    for row, spec in _checked_rows(Path(path), data, skip_bad, bad):
        (failures if is_failure(row) else specs).setdefault(row["key"], spec)
    if failed is not None:
        failed.update({key: spec for key, spec in failures.items() if key not in specs})
    return specs


def _read_bytes(path: str | Path) -> bytes:
    """The bytes of the results file ``path``, a regular file within :data:`MAX_RESULTS_BYTES`."""
    path = Path(path)
    try:
        return regular_file(path, "a results file", MAX_RESULTS_BYTES).read_bytes()
    except FileNotFoundError:
        raise FileNotFoundError(f"{path}: no such results file") from None


def _checked_rows(
    path: Path, data: bytes, skip_bad: bool, bad: list[str] | None
) -> Iterator[tuple[dict[str, Any], RunSpec]]:
    """``(row, spec)`` of every complete line of the results file ``path`` (its bytes ``data``);
    as :func:`read_rows` for bad rows."""
    for number, line in enumerate(data.split(b"\n")[:-1], start=1):
        try:
            yield _parse(line)
        except ValueError as error:
            if not skip_bad:
                raise BadRow(
                    f"{path}:{number}: not a results row ({error}): {line[:80]!r}"
                ) from None
            if bad is not None:
                bad.append(f"{path}:{number} ({error})")


@dataclass
class Results:
    """The rows of several results and run files, each run once."""

    rows: list[dict[str, Any]] = field(default_factory=list)
    """Every run's first row, in the order read."""
    failures: list[dict[str, Any]] = field(default_factory=list)
    """The failure row of every run that has no other row, in the order read."""
    files: list[Path] = field(default_factory=list)
    """The files read."""
    bad: list[str] = field(default_factory=list)
    """Where and why, of each bad row skipped."""
    duplicates: int = 0
    """Rows left out because a row of their run (the same key) was read before."""
    differing: int = 0
    """Of those, the rows whose metrics differ from the row kept."""


def result_files(path: str | Path) -> list[Path]:
    """Return ``path`` if it is a file; for a folder, every ``run.json`` and ``*.jsonl`` under
    it."""
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"{path}: no such file or folder")
    if not path.is_dir():
        return [path]
    found = sorted({*path.rglob("run.json"), *path.rglob("*.jsonl")})
    if not found:
        raise FileNotFoundError(f"{path}: a folder that holds no run.json nor *.jsonl file")
    return found


def read_results(paths: Sequence[str | Path], skip_bad: bool = False) -> Results:
    """Return the rows of results files (JSON Lines), run files (a file that is one JSON document:
    the run.json of ``hexapod train``) and folders of them (:func:`result_files`), each run once: a
    row whose key was read before is counted in ``duplicates`` and left out."""
    results = Results()
    metrics: dict[str, dict] = {}
    failures: dict[str, dict] = {}
    for path in (file for given in paths for file in result_files(given)):
        results.files.append(path)
        for row in _rows_of(path, skip_bad, results.bad):
            if is_failure(row):
                failures.setdefault(row["key"], row)
            elif row["key"] in metrics:
                results.duplicates += 1
                results.differing += row["metrics"] != metrics[row["key"]]
            else:
                metrics[row["key"]] = row["metrics"]
                results.rows.append(row)
    results.failures = [row for key, row in failures.items() if key not in metrics]
    return results


def _rows_of(path: Path, skip_bad: bool, bad: list[str]) -> list[dict[str, Any]]:
    """The rows of a run file (a file, not named ``*.jsonl``, whose text is one JSON object) or
    of a results file; as :func:`read_rows` for bad rows."""
    if path.suffix != ".jsonl":
        try:
            document = parse_json(regular_file(path, "a run file", MAX_JSON_BYTES).read_bytes())
        except ValueError:
            document = None
        if isinstance(document, dict):
            try:
                return [check_row(document)]
            except ValueError as error:
                if not skip_bad:
                    raise BadRow(f"{path}: not a results row ({error})") from None
                bad.append(f"{path} ({error})")
                return []
    return read_rows(path, skip_bad, bad)


class ResultsWriter:
    """Appends rows to a results file (created if missing); use as a context manager.

    On entry it takes an exclusive lock (a second sweep on the same file is a ``RuntimeError``),
    cuts off a torn last line and reads the runs already present (:func:`held_specs`, with
    ``skip_bad``: a bad row is no run done). ``specs`` maps each key held complete to its run's
    spec, ``failed`` each key of a run recorded as failed (and not completed since).
    """

    def __init__(self, path: str | Path, skip_bad: bool = False) -> None:
        self.path = Path(path)
        self.skip_bad = skip_bad
        self.specs: dict[str, RunSpec] = {}
        self.failed: dict[str, RunSpec] = {}
        self.bad: list[str] = []
        self._fd: int | None = None

    @property
    def keys(self):
        """The keys of the runs the file holds (a set-like view)."""
        return self.specs.keys()

    def __enter__(self) -> ResultsWriter:
        self.path.parent.mkdir(parents=True, exist_ok=True)
        fd = os.open(self.path, os.O_RDWR | os.O_CREAT | os.O_APPEND, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(fd)
            raise RuntimeError(f"{self.path}: another sweep is writing to this file") from None
        self._fd = fd
        try:
            data = _read_bytes(self.path)
            if data and not data.endswith(b"\n"):  # a torn last line: cut it off
                os.ftruncate(self._fd, data.rfind(b"\n") + 1)
                os.fsync(self._fd)
            self.specs = held_specs(self.path, self.skip_bad, self.bad, data, self.failed)
        except BaseException:
            self.close()
            raise
        return self

    def append(self, row: dict[str, Any]) -> bool:
        """Write ``row`` durably; False (and nothing written) when its run is complete in the
        file already, or is a failure row of a run recorded as failed already.

        Raises:
            OSError: the row cannot be written (a full disk: the message names the file); the
                file is left as it was.
        """
        if self._fd is None:
            raise RuntimeError("ResultsWriter.append: the writer is not open (use `with`)")
        key = row["key"]
        if key in self.specs or (is_failure(row) and key in self.failed):
            return False
        line = memoryview((json.dumps(row, separators=(",", ":"), allow_nan=False) + "\n").encode())
        size = os.fstat(self._fd).st_size
        try:
            while line:
                line = line[os.write(self._fd, line) :]
            os.fsync(self._fd)
        except OSError as error:
            os.ftruncate(self._fd, size)  # no torn row left behind
            raise OSError(
                error.errno, f"{self.path}: cannot write a results row: {error.strerror}"
            ) from None
        spec = RunSpec.from_dict(row["spec"])
        if is_failure(row):
            self.failed[key] = spec
        else:
            self.specs[key] = spec
            self.failed.pop(key, None)
        return True

    def close(self) -> None:
        if self._fd is not None:
            os.close(self._fd)  # releases the lock
            self._fd = None

    def __exit__(self, *exc_info) -> None:
        self.close()
