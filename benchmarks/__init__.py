"""benchmarks: sweeps of learners x env variants x seeds, their reports, and the ``hexapod``
command (:mod:`benchmarks.cli`)."""
