"""How much memory Python and numpy held at once while a block ran (``tracemalloc``)."""

import tracemalloc
from collections.abc import Iterator
from contextlib import contextmanager


class Peak:
    bytes: int = 0
    """The most bytes held at once while the block ran (set when it ends, also by an error)."""


@contextmanager
def peak_memory() -> Iterator[Peak]:
    """Trace the block's allocations; the :class:`Peak` yielded holds their peak once it ends."""
    peak = Peak()
    tracemalloc.start()
    try:
        yield peak
    finally:
        peak.bytes = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
