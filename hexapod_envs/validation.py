"""The checks of user input, in one place: every function returns the value in its canonical type
or raises ``ValueError`` naming the option, the value given and what is allowed.

Every package of the project (envs, learners, benchmarks) validates through these, so that one kind
of mistake gets one kind of message everywhere.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from numbers import Integral, Real
from typing import Any

import numpy as np


def is_integer(value: Any) -> bool:
    """Whether ``value`` is an integer (Python or numpy), booleans excluded."""
    return isinstance(value, Integral) and not isinstance(value, (bool, np.bool_))


def is_index_array(array: np.ndarray, high: int, shape: tuple[int, ...] | None = None) -> bool:
    """Whether ``array`` is an integer array (of ``shape``, if given) with entries in
    ``[0, high)``."""
    return (
        (shape is None or array.shape == shape)
        and np.issubdtype(array.dtype, np.integer)
        and (array.size == 0 or (array.min() >= 0 and array.max() < high))
    )


def number(
    option: str,
    value: Any,
    low: float = -np.inf,
    high: float = np.inf,
    *,
    low_open: bool = False,
    high_open: bool = False,
    infinite: bool = False,
) -> float:
    """Return ``value`` as a float in the interval from ``low`` to ``high`` (closed unless
    ``*_open``).

    NaN is never allowed; ``infinite`` admits the infinite ends of an unbounded interval (such as
    ``-inf`` for a lower bound of rewards), otherwise the number must be finite.
    """
    ok = isinstance(value, Real) and not isinstance(value, (bool, np.bool_))
    if ok:
        try:
            number = float(value)  # an integer too large for a float overflows
        except OverflowError:
            number = math.nan
        ok = not math.isnan(number) and (infinite or math.isfinite(number))
        ok = ok and (number > low if low_open else number >= low)
        ok = ok and (number < high if high_open else number <= high)
    if not ok:
        interval = f"{'(' if low_open else '['}{low}, {high}{')' if high_open else ']'}"
        kind = "a number" if infinite else "a finite number"
        raise ValueError(f"{option}: expected {kind} in {interval}, got {value!r}")
    return number


def integer(option: str, value: Any, low: int | None = None, high: int | None = None) -> int:
    """Return ``value`` as an int in ``[low, high]`` (either bound may be None: unbounded)."""
    if (
        not is_integer(value)
        or (low is not None and value < low)
        or (high is not None and value > high)
    ):
        if low is not None and high is not None:
            expected = f"an integer from {low} to {high}"
        elif low is not None:
            expected = f"an integer >= {low}"
        elif high is not None:
            expected = f"an integer <= {high}"
        else:
            expected = "an integer"
        raise ValueError(f"{option}: expected {expected}, got {value!r}")
    return int(value)


def optional_integer(option: str, value: Any, low: int | None = None) -> int | None:
    """None, or ``value`` as :func:`integer` takes it."""
    if value is None:
        return None
    if not is_integer(value) or (low is not None and value < low):
        bound = "an integer" if low is None else f"an integer >= {low}"
        raise ValueError(f"{option}: expected None or {bound}, got {value!r}")
    return int(value)


def choice(option: str, value: Any, allowed: Iterable[str]) -> str:
    """Return ``value`` if it is one of the strings ``allowed``."""
    allowed = tuple(allowed)
    if not isinstance(value, str) or value not in allowed:
        raise ValueError(f"{option}: expected one of {allowed}, got {value!r}")
    return value


def optional_choice(option: str, value: Any, allowed: Iterable[str]) -> str | None:
    """None, or ``value`` if it is one of the strings ``allowed``."""
    allowed = tuple(allowed)
    if value is not None and (not isinstance(value, str) or value not in allowed):
        raise ValueError(f"{option}: expected None or one of {allowed}, got {value!r}")
    return value


def flag(option: str, value: Any) -> bool:
    """Return ``value`` as a bool, if it is one (Python or numpy): 0 and 1 are not flags."""
    if not isinstance(value, (bool, np.bool_)):
        raise ValueError(f"{option}: expected True or False, got {value!r}")
    return bool(value)


def seed(option: str, value: Any) -> int | None:
    """None (fresh entropy) or an integer seed ``>= 0`` (numpy's ``SeedSequence`` takes any)."""
    return optional_integer(option, value, 0)


def seeds(option: str, value: Any) -> list[int]:
    """Return a non-empty sequence of integer seeds, as a list."""
    if isinstance(value, (str, bytes, Mapping)) or not isinstance(value, Iterable):
        raise ValueError(f"{option}: expected a sequence of integers >= 0, got {value!r}")
    items = list(value)
    bad = [s for s in items if not is_integer(s) or s < 0]
    if not items or bad:
        raise ValueError(
            f"{option}: expected a non-empty sequence of integers >= 0, got {items!r}"
            + (f" (bad: {bad})" if bad else "")
        )
    return [int(s) for s in items]


def text(option: str, value: Any) -> str:
    """Return ``value`` if it is a non-empty string."""
    if not isinstance(value, str) or not value:
        raise ValueError(f"{option}: expected a non-empty string, got {value!r}")
    return value


def mapping(option: str, value: Any) -> dict[str, Any]:
    """Return ``value`` as a dict, if it is a mapping whose keys are strings (a JSON object, a TOML
    table)."""
    if not isinstance(value, Mapping) or not all(isinstance(key, str) for key in value):
        raise ValueError(f"{option}: expected a table of names to values, got {value!r}")
    return dict(value)


def nonempty_list(option: str, value: Any) -> list[Any]:
    """Return ``value`` if it is a non-empty list."""
    if not isinstance(value, list) or not value:
        raise ValueError(f"{option}: expected a non-empty list, got {value!r}")
    return value


def keys(option: str, value: Any, allowed: Iterable[str]) -> dict[str, Any]:
    """Return ``value`` (None: empty) as a dict whose keys are all in ``allowed``."""
    allowed = tuple(allowed)
    if value is None:
        return {}
    if not isinstance(value, Mapping):
        raise ValueError(
            f"{option}: expected None or a dict with keys from {allowed}, got {value!r}"
        )
    unknown = sorted(set(value) - set(allowed), key=str)
    if unknown:
        raise ValueError(f"{option}: unknown key(s) {unknown}; the keys are {list(allowed)}")
    return dict(value)


def index(option: str, value: Any, high: int) -> int:
    """Return ``value`` as an int in ``[0, high)``: a Python or numpy integer, or a 0-d integer
    array of any dtype and byte order. Booleans, floats (even ``1.0``) and other shapes are refused.
    """
    if type(value) is not int:  # the common case, checked first
        if isinstance(value, np.ndarray) and value.shape == () and value.dtype.kind in "iu":
            value = value[()]
        if not is_integer(value):
            raise ValueError(f"{option}: expected an integer in [0, {high}), got {value!r}")
        value = int(value)
    if not 0 <= value < high:
        raise ValueError(f"{option}: expected an integer in [0, {high}), got {value!r}")
    return value


def index_array(option: str, value: Any, shape: tuple[int, ...], high: int) -> np.ndarray:
    """Return ``value`` as an int64 array of ``shape`` with entries in ``[0, high)``; any integer
    dtype and byte order is accepted (booleans and floats are not, nor in a list)."""
    array = np.asarray(value)
    if array.dtype.kind in "iu" and not isinstance(value, np.ndarray):
        nested = np.asarray(value, dtype=object).ravel()  # numpy reads True in [0, True] as 1
        if not all(map(is_integer, nested)):
            array = nested
    if array.shape != shape or array.dtype.kind not in "iu":
        raise ValueError(
            f"{option}: expected an integer array of shape {shape}, "
            f"got dtype {array.dtype} and shape {array.shape}"
        )
    if array.size and (array.min() < 0 or array.max() >= high):
        raise ValueError(
            f"{option}: expected integers in [0, {high}), got values from {array.min()} "
            f"to {array.max()}"
        )
    return array.astype(np.int64, copy=False)


def file_format(path: Any, data: Any, expected: str, version: int, what: str) -> dict[str, Any]:
    """Return ``data`` (a file's parsed header) if it is a dict with ``format == expected`` and
    ``version == version``; else a ValueError naming the file as not ``what`` (``"a controller
    file"``) and saying what it holds instead."""
    if not isinstance(data, dict):
        raise ValueError(f"{path}: not {what} (expected a JSON object, got {data!r:.60})")
    if data.get("format") != expected or data.get("version") != version:
        raise ValueError(
            f"{path}: not {what} of format version {version} (expected format {expected!r}; "
            f"the file has format {data.get('format')!r}, version {data.get('version')!r})"
        )
    return data


def restore_state(rng: np.random.Generator, state: Any) -> np.random.Generator:
    """Return ``rng`` set to a saved ``bit_generator.state`` (a file's), if ``state`` is one of its
    kind; else a ValueError naming ``rng``'s option."""
    kind = type(rng.bit_generator).__name__
    if not isinstance(state, Mapping) or state.get("bit_generator") != kind:
        raise ValueError(f"rng: expected a saved {kind} state, got {state!r:.80}")
    try:
        rng.bit_generator.state = dict(state)
    except (TypeError, ValueError, KeyError) as error:
        raise ValueError(f"rng: not a generator state ({error})") from None
    return rng
