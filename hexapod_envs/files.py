"""Writing files so that nothing is lost (a reader sees the old file or the new one, never half),
and reading them so that whatever is wrong with one is a ValueError that names it."""

from __future__ import annotations

import json
import math
import os
import re
import stat
import tempfile
import zipfile
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any, BinaryIO, TypeVar

import numpy as np

from hexapod_envs import validation as check

T = TypeVar("T")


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


MAX_JSON_BYTES = 64 * 2**20
"""The largest JSON file read (controller files, exported controllers, run.json): 64 MiB, some 20
million table entries of a controller file (a digit, a comma and a space each)."""

MAX_JSON_DEPTH = 64
"""The deepest nesting of arrays and objects a JSON file or line may have (the package's own nest
at most 7 deep)."""

MAX_NPZ_BYTES = 2**31
"""The largest ``.npz`` file read (2 GiB): its entries are further bounded, each by the shape its
format gives it, before one is inflated."""

MAX_NPZ_HEADER_BYTES = 16 * 2**20
"""The largest JSON header of an ``.npz`` file (16 MiB)."""

_JSON_STRING = re.compile(rb'"(?:[^"\\]+|\\.?)*"?', re.DOTALL)
"""A JSON string, or an unterminated one to the end: every quote starts a match that succeeds, so
removing the strings takes one pass, whatever the text."""
_NESTING = np.zeros(256, dtype=np.int8)
_NESTING[[ord("["), ord("{")]] = 1
_NESTING[[ord("]"), ord("}")]] = -1
_DEPTH_CHUNK = 1 << 20


def regular_file(path: str | Path, what: str, max_bytes: int) -> Path:
    """Return ``path``, if it is a regular file (or a link to one) of at most ``max_bytes`` bytes;
    else a FileNotFoundError (missing), IsADirectoryError or ValueError naming the file as ``what``
    and the bound."""
    path = Path(path)
    try:
        status = path.stat()
    except FileNotFoundError:
        raise FileNotFoundError(f"{path}: no such file{_link_target(path)}") from None
    if stat.S_ISDIR(status.st_mode):
        raise IsADirectoryError(f"{path}: is a directory, expected {what}")
    if not stat.S_ISREG(status.st_mode):
        raise ValueError(f"{path}: not a regular file, expected {what}")
    if status.st_size > max_bytes:
        raise ValueError(
            f"{path}: {status.st_size} bytes, more than {what} may have ({max_bytes} bytes)"
        )
    return path


def _link_target(path: Path) -> str:
    """Where a dangling link ``path`` points, as a clause of a message ('' for no link)."""
    return f" (a link to {path.resolve()})" if path.is_symlink() else ""


def parse_json(data: str | bytes, max_depth: int = MAX_JSON_DEPTH) -> Any:
    """Return the JSON value of ``data``; a ValueError if it is not JSON (nor UTF-8), or if its
    arrays and objects nest deeper than ``max_depth`` (checked before parsing, so no recursion
    error)."""
    raw = data.encode() if isinstance(data, str) else data
    if _deepest(raw) > max_depth:
        raise ValueError(f"nested more than {max_depth} deep")
    return json.loads(raw)  # a UnicodeDecodeError or JSONDecodeError is a ValueError too


def _deepest(raw: bytes) -> int:
    """How deep the brackets outside the strings of ``raw`` nest (a megabyte at a time)."""
    structure = _JSON_STRING.sub(b"", raw)
    deepest = depth = 0
    for start in range(0, len(structure), _DEPTH_CHUNK):
        chunk = np.frombuffer(structure[start : start + _DEPTH_CHUNK], dtype=np.uint8)
        levels = depth + np.cumsum(_NESTING[chunk], dtype=np.int64)
        deepest, depth = max(deepest, int(levels.max())), int(levels[-1])
    return deepest


def read_json(path: str | Path, what: str, max_bytes: int = MAX_JSON_BYTES) -> Any:
    """Return the JSON value of the file ``path``; a file that is not UTF-8 JSON (empty, truncated,
    binary, nested too deep, a number of too many digits), not a regular file or larger than
    ``max_bytes`` is a ValueError naming it as ``what`` (a missing one, FileNotFoundError)."""
    path = regular_file(path, what, max_bytes)
    with path.open("rb") as file:
        data = file.read(max_bytes + 1)  # the file may have grown since it was checked
    if len(data) > max_bytes:
        raise ValueError(f"{path}: more than {what} may have ({max_bytes} bytes)")
    try:
        return parse_json(data)
    except ValueError as error:
        raise ValueError(f"{path}: not {what} (not JSON: {error})") from None


class NpzEntries:
    """The arrays of an open ``.npz`` file, each inflated only when asked for and only once its
    header (shape, dtype) is the one asked for: a file cannot make its reader allocate more than
    its format allows."""

    def __init__(self, archive: zipfile.ZipFile, path: Path, what: str) -> None:
        self._archive = archive
        self.path = path
        self.what = what
        self.names = frozenset(
            name.removesuffix(".npy") for name in archive.namelist() if name.endswith(".npy")
        )

    def read(self, name: str, shape: tuple[int, ...], dtype: np.dtype | str) -> np.ndarray:
        """Return the entry ``name``, if it has ``shape`` and the dtype ``dtype`` (a dtype: exactly
        it; a string: any dtype of those numpy kinds, ``"iu"`` for the integers); else a ValueError
        naming the file, the entry and what it holds."""
        if name not in self.names:
            raise self._not_it(f"no entry {name!r}")
        try:
            with self._archive.open(f"{name}.npy") as file:
                found_shape, fortran, found = _npy_header(file)
                fits = found == dtype if isinstance(dtype, np.dtype) else found.kind in dtype
                if found_shape != tuple(shape) or not fits or found.hasobject:
                    expected = dtype if isinstance(dtype, np.dtype) else f"dtype kind {dtype!r}"
                    raise ValueError(
                        f"entry {name!r}: expected shape {tuple(shape)} of {expected}, got shape "
                        f"{found_shape} of {found}"
                    )
                return _npy_data(file, found_shape, fortran, found, name)
        except (ValueError, OSError, EOFError, zipfile.BadZipFile) as error:
            raise self._not_it(str(error)) from None

    def _not_it(self, why: str) -> ValueError:
        return ValueError(f"{self.path}: not {self.what} ({why})")

    def read_text(self, name: str, max_bytes: int) -> str:
        """Return the string entry ``name`` (a 0-d unicode array) of at most ``max_bytes`` bytes."""
        if name not in self.names:
            raise ValueError(f"no {name}")
        with self._archive.open(f"{name}.npy") as file:
            shape, fortran, dtype = _npy_header(file)
            if shape != () or dtype.kind != "U":
                raise ValueError(f"its {name} is not a string")
            if dtype.itemsize > max_bytes:
                raise ValueError(f"its {name} has {dtype.itemsize} bytes, more than {max_bytes}")
            return str(_npy_data(file, shape, fortran, dtype, name).item())


def _npy_header(file: BinaryIO) -> tuple[tuple[int, ...], bool, np.dtype]:
    version = np.lib.format.read_magic(file)
    if version == (1, 0):
        shape, fortran, dtype = np.lib.format.read_array_header_1_0(file)
    elif version in ((2, 0), (3, 0)):
        shape, fortran, dtype = np.lib.format.read_array_header_2_0(file)
    else:
        raise ValueError(f"an array of unknown format version {version}")
    return tuple(shape), fortran, dtype


def _npy_data(
    file: BinaryIO, shape: tuple[int, ...], fortran: bool, dtype: np.dtype, name: str
) -> np.ndarray:
    count = math.prod(shape)
    data = file.read(count * dtype.itemsize)
    if len(data) != count * dtype.itemsize:
        raise ValueError(f"entry {name!r} is truncated")
    return np.frombuffer(data, dtype=dtype).reshape(shape, order="F" if fortran else "C").copy()


@contextmanager
def read_npz(
    path: str | Path, header: str, what: str, max_bytes: int = MAX_NPZ_BYTES
) -> Iterator[tuple[Any, NpzEntries]]:
    """Open the ``.npz`` file ``path``: its JSON header (the string entry named ``header``) and
    its other entries, to be read one by one (:meth:`NpzEntries.read`), without pickle. Whatever
    is wrong with the file (not a regular file, too large, not a zip, truncated, no or a bad
    header, an entry of another shape or dtype) is a ValueError naming it as ``what`` (a missing
    one, FileNotFoundError)."""
    path = regular_file(path, what, max_bytes)
    try:
        with zipfile.ZipFile(path) as archive:
            entries = NpzEntries(archive, path, what)
            try:
                data = parse_json(entries.read_text(header, MAX_NPZ_HEADER_BYTES))
            except json.JSONDecodeError as error:
                raise ValueError(f"its {header} is not JSON ({error})") from None
            yield data, entries
    except (ValueError, OSError, EOFError, zipfile.BadZipFile, KeyError) as error:
        message = str(error)
        if message.startswith(f"{path}: "):
            raise
        raise ValueError(f"{path}: not {what} ({message})") from None


def load_npz(
    path: str | Path,
    header: str,
    what: str,
    file_format: tuple[str, int],
    build: Callable[[dict[str, Any], NpzEntries], T],
) -> T:
    """Build an object from the ``.npz`` file ``path``, without pickle.

    Args:
        path, header, what: as :func:`read_npz` takes them.
        file_format: the format name and version the header must state
            (:func:`hexapod_envs.validation.file_format`).
        build: makes the object from the header and the entries.

    Returns:
        What ``build`` returns.

    Raises:
        ValueError: naming the file, for whatever is wrong with it or with what it holds
            (:func:`naming_the_file`); FileNotFoundError for a missing one.
    """
    with read_npz(path, header, what) as (meta, entries):
        check.file_format(path, meta, *file_format, what)
        with naming_the_file(path):
            return build(meta, entries)


def gif_file(path: str | Path) -> Path:
    """Return ``path`` as a Path if its name ends in ``.gif`` (what is written there is a GIF); else
    a ValueError naming it."""
    path = Path(path)
    if path.suffix.lower() != ".gif":
        raise ValueError(f"{path}: expected a file name ending in .gif (a GIF is written there)")
    return path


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
