"""Writing the benchmarks' text files (the reproduction's, train's, report's), each atomically (a
temporary file, then ``os.replace``: :func:`hexapod_envs.files.write_atomically`)."""

from __future__ import annotations

import csv
import io
import json
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

from hexapod_envs.files import write_atomically


def write_text(path: Path, text: str) -> Path:
    data = text.encode()
    write_atomically(path, lambda file: file.write(data))
    return path


def write_json(path: Path, data: Any) -> Path:
    """JSON with a trailing newline; NaN or infinity is an error (they are not JSON)."""
    return write_text(path, json.dumps(data, indent=1, allow_nan=False) + "\n")


def write_csv(path: Path, header: Sequence[str], rows: Iterable[Sequence[Any]]) -> Path:
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(header)
    writer.writerows(rows)
    return write_text(path, out.getvalue())
