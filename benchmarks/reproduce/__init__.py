"""``hexapod reproduce``: the paper (Barfoot, Earon & D'Eleuterio) end to end.

One module per job: :mod:`~benchmarks.reproduce.effort` (what a full, quick or smoke run
spends), :mod:`~benchmarks.reproduce.figure3` (the GA's tripod controller on Cruse),
:mod:`~benchmarks.reproduce.kafka_run` (the paper's cooperative Q-learning run on Kafka, shared by)
:mod:`~benchmarks.reproduce.figure5` (odometer, its cubic slope, ``p_explore``) and
:mod:`~benchmarks.reproduce.figure6` (gait diagrams of four windows of the run),
:mod:`~benchmarks.reproduce.baselines` (every per-step learner over many seeds),
:mod:`~benchmarks.reproduce.gait_png` (a gait diagram as a picture),
:mod:`~benchmarks.reproduce.report` (report.md and results.json) and
:mod:`~benchmarks.reproduce.pipeline` (the stages in order, with a progress bar).
"""
