"""The results file of a sweep: append-only JSON Lines, one row per completed run.

A row is written whole, with one ``write`` of the line and its newline, then ``fsync``: a run is
in the file once its row is complete, and never before. A process killed mid-write leaves at most
a torn last line without its newline; readers ignore it, and the next writer cuts it off before
appending (that run had not completed, so it runs again). Each row carries its run's key (the hash
of its spec), which is how a resumed sweep skips the runs that are done, and the writer refuses a
key it already holds, so no run is ever recorded twice. One writer at a time holds an exclusive
lock on the file.
"""

from __future__ import annotations

import fcntl
import json
import os
from pathlib import Path
from typing import Any

ROW_FORMAT = "hexapod-gaits/sweep-result"
ROW_VERSION = 1


def make_row(
    key: str, spec: dict, metrics: dict, curve: dict, timing: dict[str, float]
) -> dict[str, Any]:
    """A results row. ``timing`` (wall-clock seconds) is the one part that is not a function of
    the spec."""
    return {
        "format": ROW_FORMAT,
        "version": ROW_VERSION,
        "key": key,
        "spec": spec,
        "metrics": metrics,
        "curve": curve,
        "timing": timing,
    }


def _complete_lines(data: bytes) -> list[bytes]:
    """The lines of ``data`` that end with a newline (a torn last line is dropped)."""
    return data.split(b"\n")[:-1]


def read_rows(path: str | Path) -> list[dict[str, Any]]:
    """Every complete row of a results file, in the order written.

    Raises ``FileNotFoundError`` for a missing file and ``ValueError`` naming the line for a line
    that is not a results row (the file is damaged or is not a results file).
    """
    path = Path(path)
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        raise FileNotFoundError(f"{path}: no such results file") from None
    rows = []
    for number, line in enumerate(_complete_lines(data), start=1):
        try:
            row = json.loads(line)
        except (json.JSONDecodeError, UnicodeDecodeError):
            row = None
        if not (
            isinstance(row, dict)
            and row.get("format") == ROW_FORMAT
            and row.get("version") == ROW_VERSION
            and isinstance(row.get("key"), str)
        ):
            raise ValueError(
                f"{path}:{number}: not a results row of format {ROW_FORMAT!r} version "
                f"{ROW_VERSION}: {line[:80]!r}"
            )
        rows.append(row)
    return rows


class ResultsWriter:
    """Appends rows to a results file (created if missing); use as a context manager.

    On entry it takes an exclusive lock (a second sweep on the same file is a ``RuntimeError``),
    cuts off a torn last line and reads the keys already present.
    """

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self.keys: set[str] = set()
        self._fd: int | None = None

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
            self._cut_torn_line()
            self.keys = {row["key"] for row in read_rows(self.path)}
        except BaseException:
            self.close()
            raise
        return self

    def _cut_torn_line(self) -> None:
        data = self.path.read_bytes()
        if data and not data.endswith(b"\n"):
            os.ftruncate(self._fd, data.rfind(b"\n") + 1)
            os.fsync(self._fd)

    def append(self, row: dict[str, Any]) -> bool:
        """Write ``row`` durably; False (and nothing written) when its key is already there."""
        if self._fd is None:
            raise RuntimeError("ResultsWriter.append: the writer is not open (use `with`)")
        if row["key"] in self.keys:
            return False
        line = memoryview((json.dumps(row, separators=(",", ":"), allow_nan=False) + "\n").encode())
        while line:
            line = line[os.write(self._fd, line) :]
        os.fsync(self._fd)
        self.keys.add(row["key"])
        return True

    def close(self) -> None:
        if self._fd is not None:
            os.close(self._fd)  # releases the lock
            self._fd = None

    def __exit__(self, *exc_info) -> None:
        self.close()
