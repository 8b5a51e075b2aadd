"""How fast the package is, each figure against a floor measured in the same run.

Every measurement is warmed up, repeated, and reported as its best time; actions are valid and
drawn before timing. The modules:

- :mod:`~benchmarks.throughput.timing`: a row, how it is timed, and the table and JSON of rows;
- :mod:`~benchmarks.throughput.kinematic_rows`: the envs, the batched learners, the GA's fitness
  and the compiled tables;
- :mod:`~benchmarks.throughput.body_rows`: the MuJoCo body: the tripods walked, one physics env's
  and one robot's speed against their floors, a batch on two threads, the paper's experiment
  learned on the body, and the agreement with the kinematic model;
- :mod:`~benchmarks.throughput.continuous_rows`: the body's continuous face: its control steps
  per second against the discrete face's decisions, and its simulated seconds per wall second
  beside Gymnasium's Ant-v5 and MaMuJoCo's Ant 2x4 (each skipped with a line when its library is
  not installed);
- :mod:`~benchmarks.throughput.torchrl_rows` (with the ``[marl]`` extra): the batched TorchRL env
  against the package's batch env and against TorchRL's ``PettingZooWrapper``;
- :mod:`~benchmarks.throughput.report`: every row, as ``hexapod throughput`` prints and writes
  them.

    python -m benchmarks.throughput [--quick] [--out DIR]   (or: hexapod throughput)
"""
