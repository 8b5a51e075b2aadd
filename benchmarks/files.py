"""Writing the benchmarks' text files (the reproduction's, train's, report's), each atomically (a
temporary file, then ``os.replace``: :func:`hexapod_envs.files.write_atomically`)."""

from __future__ import annotations

import csv
import io
import json
import math
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

from hexapod_envs.files import write_atomically


def write_text(path: Path, text: str) -> Path:
    data = text.encode()
    write_atomically(path, lambda file: file.write(data))
    return path


def write_json(path: Path, data: Any) -> Path:
    """JSON with a trailing newline; NaN or infinity is a ``ValueError`` naming the file and
    where in ``data`` it is (they are not JSON: a statistic that can be undefined is None)."""
    where = non_finite(data)
    if where is not None:
        raise ValueError(f"{path}: {where} is not a finite number, which JSON cannot hold")
    return write_text(path, json.dumps(data, indent=1, allow_nan=False) + "\n")


def non_finite(data: Any, where: str = "the value") -> str | None:
    """Where in ``data`` (dicts, lists, numbers) the first NaN or infinity is, as
    ``the value["a"][0]``; None for none."""
    if isinstance(data, float) and not math.isfinite(data):
        return f"{where} ({data})"
    items = (
        data.items()
        if isinstance(data, dict)
        else enumerate(data)
        if isinstance(data, (list, tuple))
        else ()
    )
    for key, value in items:
        found = non_finite(value, f"{where}[{key!r}]")
        if found is not None:
            return found
    return None


def write_csv(path: Path, header: Sequence[str], rows: Iterable[Sequence[Any]]) -> Path:
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(header)
    writer.writerows(rows)
    return write_text(path, out.getvalue())
