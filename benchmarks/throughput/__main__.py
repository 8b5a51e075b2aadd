"""Run ``hexapod throughput`` as ``python -m benchmarks.throughput``."""

import sys

from benchmarks.cli import main

raise SystemExit(main(["throughput", *sys.argv[1:]]))
