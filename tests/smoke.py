"""The seed of the session's one smoke reproduction (the ``smoke_reproduction`` fixture), which the
tests of ``hexapod reproduce`` compare their own runs against."""

SMOKE_SEED = 3
"""The seed of the session's smoke reproduction."""
