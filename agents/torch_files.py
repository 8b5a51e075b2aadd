"""Bounded reads of the files ``torch.save`` writes for the deep learners (docs/design.md §5).

A deep learner's file is read with ``torch.load(weights_only=True, mmap=True)`` only after
:func:`check_archive` has found it the stored zip ``torch.save`` writes (so no tensor holds more
bytes than the file, and its pickle is small), and after :func:`check_declared_size` has found
the networks its metadata declares small enough for the file; :func:`check_weights` then checks
the mapped tensors against the learner's networks before any is copied.
"""

from __future__ import annotations

import itertools
import zipfile
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import torch

MAX_FILE_BYTES = 2**30
"""The largest saved deep learner read (1 GiB): the networks' float32 weights (a DQN's twice,
online and target), stored uncompressed."""
MAX_METADATA_BYTES = 16 * 2**20
"""The largest pickled part of a saved learner (its metadata string and the state dict's keys)."""


def check_archive(path: Path, what: str) -> None:
    """Check that ``path`` is the zip ``torch.save`` writes: its members stored (never compressed)
    and its pickle within :data:`MAX_METADATA_BYTES`.

    Args:
        path: the file.
        what: the file's kind, for messages (``"a DQN baseline file"``).

    Raises:
        ValueError: not a zip (e.g. truncated), a compressed member, or too large a pickle.
    """
    try:
        with zipfile.ZipFile(path) as archive:
            members = archive.infolist()
    except (zipfile.BadZipFile, OSError, EOFError) as error:
        raise ValueError(f"{path}: not {what} (not a torch zip file: {error})") from None
    for member in members:
        if member.compress_type != zipfile.ZIP_STORED:
            raise ValueError(
                f"{path}: not {what} (its member {member.filename} is compressed; "
                "torch.save stores them)"
            )
        if member.filename.endswith("data.pkl") and member.file_size > MAX_METADATA_BYTES:
            raise ValueError(
                f"{path}: not {what} (its {member.filename} has {member.file_size} bytes, "
                f"more than {MAX_METADATA_BYTES})"
            )


def check_declared_size(arch: Sequence[int], networks: int, file_bytes: int) -> None:
    """Check that a file of ``file_bytes`` can hold ``networks`` MLPs of hidden widths ``arch``,
    before they are built.

    Each MLP has at least ``sum(w_i * w_(i+1)) + sum(w_i) + w_first + w_last`` float32 weights:
    its hidden layers' weights and biases, and one input and one output at least.

    Raises:
        ValueError: naming ``net_arch``, the bytes it needs and the file's.
    """
    weights = sum(a * b for a, b in itertools.pairwise(arch)) + sum(arch) + arch[0] + arch[-1]
    needed = networks * 4 * weights
    if needed > file_bytes:
        raise ValueError(
            f"hyperparameters: net_arch {list(arch)} needs at least {needed} bytes of weights, "
            f"the file has {file_bytes}"
        )


def check_weights(saved: Any, model: Mapping[str, torch.Tensor]) -> None:
    """Check that saved weights (mapped, not yet read) are the model's: its names, shapes and
    dtypes.

    Raises:
        ValueError: not a table of tensors, a missing or unknown name, or another shape or dtype
            (named ``policy``).
    """
    if not isinstance(saved, dict):
        raise ValueError(f"policy: expected a table of tensors, got {saved!r:.80}")
    if set(saved) != set(model):
        missing, unknown = sorted(set(model) - set(saved)), sorted(set(saved) - set(model), key=str)
        raise ValueError(f"policy: tensors missing {missing}, unknown {unknown!r:.200}")
    for name, tensor in model.items():
        found = saved[name]
        if isinstance(found, torch.Tensor) and (found.shape, found.dtype) == (
            tensor.shape,
            tensor.dtype,
        ):
            continue
        what = (
            f"shape {tuple(found.shape)} of {found.dtype}"
            if isinstance(found, torch.Tensor)
            else f"a {type(found).__name__}"
        )
        raise ValueError(
            f"policy: {name} has {what}, the model has {tuple(tensor.shape)} of {tensor.dtype}"
        )
