"""``hexapod reproduce``: the paper (Barfoot, Earon & D'Eleuterio) end to end, then past it.

The experiments, one module each, are :mod:`benchmarks.reproduce.experiments` (their contract:
:mod:`~benchmarks.reproduce.experiment`); the pipeline runs them
(:mod:`~benchmarks.reproduce.jobs` and :mod:`~benchmarks.reproduce.pipeline`: their jobs on a pool,
with a progress bar) and :mod:`~benchmarks.reproduce.report` writes report.md and results.json.
What they build on, one module per job: :mod:`~benchmarks.reproduce.kafka` (the paper's Kafka
experiment and settings), :mod:`~benchmarks.reproduce.figure3` (the GA's tripod controller on
Cruse) and :mod:`~benchmarks.reproduce.beyond` (six unshared tables past its symmetry bound),
:mod:`~benchmarks.reproduce.kafka_run` (the paper's cooperative Q-learning run on Kafka, shared by)
:mod:`~benchmarks.reproduce.figure5` (odometer, its cubic slope, ``p_explore``) and
:mod:`~benchmarks.reproduce.figure6` (gait diagrams of four windows of the run),
:mod:`~benchmarks.reproduce.baselines` (every per-step learner over many seeds),
:mod:`~benchmarks.reproduce.sensitivity` (cooperative Q-learning under what the paper leaves open),
:mod:`~benchmarks.reproduce.damage` (the learners under noise and a stuck leg),
:mod:`~benchmarks.reproduce.physics` (the jobs on the MuJoCo body), with
:mod:`~benchmarks.reproduce.physics_walks`, :mod:`~benchmarks.reproduce.physics_summary`,
:mod:`~benchmarks.reproduce.physics_files` and :mod:`~benchmarks.reproduce.physics_report`,
:mod:`~benchmarks.reproduce.training` and :mod:`~benchmarks.reproduce.scoring` (sweep runs scored
exactly), :mod:`~benchmarks.reproduce.gait_png` (a gait diagram as a picture) and
:mod:`~benchmarks.reproduce.markdown` (the report's bits of Markdown).
"""
