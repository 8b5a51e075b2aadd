"""Writing files so that nothing is lost (a reader sees the old file or the new one, never half),
and reading them so that whatever is wrong with one is a ValueError that names it."""

from __future__ import annotations

import json
import os
import tempfile
import zipfile
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any, BinaryIO

import numpy as np


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_atomically(path: str | Path, write: Callable[[BinaryIO], object]) -> Path:
    """Call ``write(file)`` on a temporary file beside ``path``, then move it into place.

    Raises:
        OSError: the file cannot be written (a full disk): the message names ``path``; no
            temporary file is left.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as file:
            write(file)
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes it private; give it a new file's mode
        os.replace(tmp, path)
    except OSError as error:
        Path(tmp).unlink(missing_ok=True)
        message = f"{path}: cannot write it: {error.strerror or error}"
        raise type(error)(error.errno, message) from None
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def read_json(path: str | Path, what: str) -> Any:
    """The JSON value of the file ``path``; a file that is not UTF-8 JSON (empty, truncated,
    binary) is a ValueError naming it as ``what`` (a missing one, FileNotFoundError)."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
        return json.loads(text)
    except FileNotFoundError:
        raise FileNotFoundError(f"{path}: no such file") from None
    except IsADirectoryError:
        raise IsADirectoryError(f"{path}: is a directory, expected {what}") from None
    except (UnicodeDecodeError, json.JSONDecodeError, RecursionError) as error:
        raise ValueError(f"{path}: not {what} (not JSON: {error})") from None


def read_npz(path: str | Path, header: str, what: str) -> tuple[Any, dict[str, np.ndarray]]:
    """The JSON header (the string array named ``header``) and the other arrays of an ``.npz``
    file, read without pickle. Whatever is wrong with the file (not a zip, truncated, no or a bad
    header, object arrays) is a ValueError naming it as ``what`` (a missing one,
    FileNotFoundError)."""
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"{path}: no such file")
    if path.is_dir():
        raise IsADirectoryError(f"{path}: is a directory, expected {what}")
    try:
        with np.load(path, allow_pickle=False) as data:
            if header not in data.files:
                raise ValueError(f"no {header}")
            text = data[header]
            arrays = {key: data[key] for key in data.files if key != header}
        if text.shape != () or text.dtype.kind != "U":
            raise ValueError(f"its {header} is not a string")
        return json.loads(text.item()), arrays
    except (ValueError, OSError, EOFError, zipfile.BadZipFile, KeyError) as error:
        raise ValueError(f"{path}: not {what} ({error})") from None


@contextmanager
def naming_the_file(path: str | Path) -> Iterator[None]:
    """Whatever building an object from ``path``'s contents raises (a missing key, a value of the
    wrong type, out of range, too large, arrays that do not fit) becomes a ValueError naming the
    file and the problem: one error type for every malformed file."""
    try:
        yield
    except KeyError as error:
        raise ValueError(f"{path}: missing {error}") from None
    except (TypeError, ValueError, OverflowError, AttributeError, RuntimeError) as error:
        message = str(error)
        raise ValueError(
            message if message.startswith(f"{path}: ") else f"{path}: {message}"
        ) from None
