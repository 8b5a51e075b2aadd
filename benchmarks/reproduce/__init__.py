"""``hexapod reproduce``: the paper (Barfoot, Earon & D'Eleuterio) end to end, then past it.

One module per job: :mod:`~benchmarks.reproduce.effort` (what a full, quick or smoke run spends),
:mod:`~benchmarks.reproduce.kafka` (the paper's Kafka experiment for any learner and seeds),
:mod:`~benchmarks.reproduce.figure3` (the GA's tripod controller on Cruse) and
:mod:`~benchmarks.reproduce.beyond` (six unshared tables past its symmetry bound),
:mod:`~benchmarks.reproduce.kafka_run` (the paper's cooperative Q-learning run on Kafka, shared by)
:mod:`~benchmarks.reproduce.figure5` (odometer, its cubic slope, ``p_explore``) and
:mod:`~benchmarks.reproduce.figure6` (gait diagrams of four windows of the run),
:mod:`~benchmarks.reproduce.baselines` (every per-step learner over many seeds),
:mod:`~benchmarks.reproduce.sensitivity` (cooperative Q-learning under what the paper leaves open),
:mod:`~benchmarks.reproduce.damage` (the learners under noise and a stuck leg),
:mod:`~benchmarks.reproduce.training` and :mod:`~benchmarks.reproduce.scoring` (sweep runs scored
exactly), :mod:`~benchmarks.reproduce.gait_png` (a gait diagram as a picture),
:mod:`~benchmarks.reproduce.report` (report.md and results.json),
:mod:`~benchmarks.reproduce.jobs` and :mod:`~benchmarks.reproduce.pipeline` (the stages as jobs
on a pool, with a progress bar).
"""
