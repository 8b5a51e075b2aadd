"""The BenchMARL tasks: configured in code (no yaml), importable, every algorithm of the command
run for a tiny budget on Kafka, and the command's output and bad input."""

from __future__ import annotations

import math
import pickle
import subprocess
import sys

import pytest
import torch
from torchrl.envs.utils import check_env_specs

from hexapod_envs import benchmarl as hexapod_benchmarl
from hexapod_envs.benchmarl import ALGORITHMS, HexapodTask, HexapodTaskClass, experiment


@pytest.mark.parametrize("task", list(HexapodTask), ids=lambda t: t.name)
def test_every_task_needs_no_yaml_and_makes_a_checked_env(task):
    made = task.get_task({"max_cycles": 3})
    assert isinstance(made, HexapodTaskClass) and made.config["max_cycles"] == 3
    env = made.get_env_fun(2, False, 0, "cpu")()
    check_env_specs(env)
    assert made.group_map(env) == {"legs": list(env.model.morphology.names)}
    assert set(made.observation_spec(env).keys()) == {"legs"}
    state = made.state_spec(env)["state"].shape
    if made.continuous:  # every joint's angle and velocity, the torso's readings
        assert state == (env.body.state_size,) and made.supports_continuous_actions()
        assert made.action_spec(env)["legs", "action"].shape == (6, 2)
    else:  # the joint zones one-hot
        assert state == (6 * env.model.n_zones,) and made.supports_discrete_actions()
    assert pickle.loads(pickle.dumps(made)) == made  # BenchMARL pickles it into config.pkl


@pytest.fixture
def one_thread():
    """Torch on one thread (small MLPs run fastest so), restored after the test."""
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(threads)


@pytest.mark.usefixtures("one_thread")
@pytest.mark.parametrize("algorithm", sorted(ALGORITHMS))
def test_each_algorithm_runs_on_kafka_for_a_tiny_budget(algorithm, tmp_path):
    task = HexapodTask.KAFKA.get_task()
    tiny = {"off_policy_n_optimizer_steps": 2, "on_policy_n_minibatch_iters": 1}
    run = experiment(algorithm, task, 200, seed=0, folder=str(tmp_path), n_envs=2, **tiny)
    run.run()
    assert run.total_frames == 200
    score = hexapod_benchmarl.greedy_return(run, task, episodes=2)
    assert 0.0 <= score <= hexapod_benchmarl.optimum(task) == 60.0


@pytest.mark.usefixtures("one_thread")
@pytest.mark.parametrize("algorithm", ["mappo", "masac"])
def test_continuous_algorithms_run_on_the_bodys_continuous_face(algorithm, tmp_path):
    task = HexapodTask.KAFKA_PHYSICS_CONTINUOUS.get_task({"max_cycles": 5})
    tiny = {"off_policy_n_optimizer_steps": 2, "on_policy_n_minibatch_iters": 1}
    run = experiment(algorithm, task, 100, seed=0, folder=str(tmp_path), n_envs=2, **tiny)
    run.run()
    assert run.total_frames == 100
    score = hexapod_benchmarl.greedy_return(run, task, episodes=2)
    assert math.isfinite(score) and score <= hexapod_benchmarl.optimum(task)
    actions = run.policy(run.test_env.reset())["legs", "action"]  # servo targets in [-1, 1]
    assert actions.dtype == torch.float32 and actions.abs().max() <= 1


def test_the_command_prints_the_greedy_return_against_the_optimum_and_refuses_bad_input(
    tmp_path, capsys
):
    command = [sys.executable, "-m", "hexapod_envs.benchmarl", "--algorithm", "vdn"]
    result = subprocess.run([*command, "--frames", "100"], capture_output=True, text=True,
                            cwd=tmp_path, timeout=300)  # fmt: skip
    assert result.returncode == 0, result.stderr
    assert "vdn on kafka: greedy_return: " in result.stdout and "optimum: 60.0" in result.stdout
    assert hexapod_benchmarl.main(["--frames", "0"]) == 2
    assert "frames: expected an integer >= 1, got 0" in capsys.readouterr().err
