"""The deep learners: the built-in PPOs, an SB3 learner in a few lines and a plain-torch one in a
page, both installed as entry-point plug-ins and run by name through ``hexapod train`` and
``hexapod sweep``; the greedy tables, seeding, torch threads and files the base gives them all."""

from __future__ import annotations

import csv
import json
import os
import re
import subprocess
import sys
import textwrap
import zipfile
from pathlib import Path

import numpy as np
import pytest
import torch
from zips import rezipped

from agents.callbacks import CurveRecorder
from agents.deep import DeepLearner
from agents.episodes import run_episode
from agents.registry import ENTRY_POINT_GROUP, LEARNERS, LearnerRegistry
from hexapod_envs import cruse_v0, kafka_v0

SB3_PLUGIN = textwrap.dedent(
    '''
    from stable_baselines3 import A2C

    from agents.sb3_learner import SharedSB3Learner


    class SharedA2C(SharedSB3Learner):
        """One A2C shared by every leg (its role in the features)."""

        name = "shared_a2c"
        algorithm = A2C
        defaults = {"gamma": 0.9, "n_steps": 8, "learning_rate": 3e-3}
    '''
)
TORCH_PLUGIN = textwrap.dedent(
    '''
    import numpy as np
    import torch

    from agents.deep import TorchLearner


    class NeuralQ(TorchLearner):
        """One-step Q-learning of one network shared by every leg, epsilon-greedy, no replay."""

        name = "neural_q"
        gamma, epsilon, learning_rate = 0.9, 0.2, 3e-3

        def policy(self, inputs):
            return self.network(inputs)

        def learn(
            self, env, episodes=None, steps=None, callbacks=None, progress_bar=False,
            reset_options=None,
        ):
            optimiser = torch.optim.Adam(self.network.parameters(), lr=self.learning_rate)
            with self.training(env, episodes, steps, callbacks, progress_bar, reset_options) as run:
                observations = run.reset()
                while run.running:
                    q = self.policy(torch.as_tensor(observations))
                    greedy = q.argmax(1).numpy()
                    random = self.rng.integers(0, q.shape[1], len(greedy))
                    actions = np.where(self.rng.random(len(greedy)) < self.epsilon, random, greedy)
                    observations, rewards, dones = run.step(actions)
                    with torch.no_grad():
                        best = self.policy(torch.as_tensor(observations)).max(1).values
                    target = torch.as_tensor(rewards) + self.gamma * best * torch.as_tensor(~dones)
                    taken = q[torch.arange(len(actions)), torch.as_tensor(actions)]
                    loss = (taken - target).pow(2).mean()
                    optimiser.zero_grad()
                    loss.backward()
                    optimiser.step()
            return self
    '''
)
BUILT_INS = ("shared_ppo", "central_ppo", "shared_dqn", "central_dqn")
PLUGINS = {"shared_a2c": "a2c_plugin:SharedA2C", "neural_q": "torch_plugin:NeuralQ"}


@pytest.fixture(scope="module")
def plugin(tmp_path_factory) -> Path:
    """A folder holding the two learners' modules and an installed distribution's metadata that
    declares them as entry points."""
    root = tmp_path_factory.mktemp("deep_plugin")
    (root / "a2c_plugin.py").write_text(SB3_PLUGIN)
    (root / "torch_plugin.py").write_text(TORCH_PLUGIN)
    info = root / "deep_plugin-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: deep-plugin\nVersion: 0.1\n")
    points = "".join(f"{name} = {entry}\n" for name, entry in PLUGINS.items())
    (info / "entry_points.txt").write_text(f"[{ENTRY_POINT_GROUP}]\n{points}")
    return root


@pytest.fixture(scope="module")
def registry(plugin) -> dict[str, type]:
    """The built-in deep learners and the plug-ins, found by entry point as installed."""
    sys.path.insert(0, str(plugin))
    found = LearnerRegistry()
    yield {
        **{name: LEARNERS[name] for name in BUILT_INS},
        **{name: found[name] for name in PLUGINS},
    }
    sys.path.remove(str(plugin))


def test_the_plugins_are_a_few_lines():
    assert len(SB3_PLUGIN.strip().splitlines()) <= 15
    assert len(TORCH_PLUGIN.strip().splitlines()) <= 60


def greedy_agrees_with_act(learner, env) -> None:
    """The greedy lookup table acts as the learner's greedy ``act`` on a whole episode."""
    controller = learner.greedy_controller()
    policy = lambda obs: learner.act(obs, explore=False)  # noqa: E731
    assert run_episode(env, controller.act, seed=0) == run_episode(env, policy, seed=0)


@pytest.mark.parametrize("name", ["shared_ppo", "central_ppo", "shared_a2c", "neural_q"])
def test_every_deep_learner_learns_records_curves_and_reads_back_its_greedy_table(
    name, registry, tmp_path
):
    env = kafka_v0.parallel_env()
    threads = torch.get_num_threads()
    curves = CurveRecorder()
    learner = registry[name](env, seed=3, n_envs=2).learn(env, steps=200, callbacks=[curves])
    assert torch.get_num_threads() == threads  # one thread while learning, then restored
    assert learner.num_timesteps == len(curves.arrays()["step_reward"]) == 200
    assert len(curves.arrays()["episode_return"]) == 20  # Kafka: 10 steps an episode
    greedy_agrees_with_act(learner, env)
    learner.save(tmp_path / "learner.pt")
    loader = DeepLearner if name in BUILT_INS else type(learner)  # a built-in: by its name
    loaded = loader.load(tmp_path / "learner.pt", env)
    assert type(loaded) is type(learner)
    for key, table in learner.greedy_controller().tables.items():
        np.testing.assert_array_equal(loaded.greedy_controller().tables[key], table)
    again = registry[name](env, seed=3, n_envs=2).learn(env, steps=200)
    for key, table in learner.greedy_controller().tables.items():
        np.testing.assert_array_equal(again.greedy_controller().tables[key], table)


@pytest.mark.parametrize("name", ["shared_ppo", "central_ppo", "neural_q"])
def test_every_deep_learner_loads_within_the_file_bounds(name, registry, tmp_path):
    env, path = kafka_v0.parallel_env(), tmp_path / "learner.pt"
    learner = registry[name](env, seed=0, n_envs=1)
    loader = DeepLearner if name in BUILT_INS else type(learner)
    what = re.escape(loader.file_description)  # the base's until the file names its learner
    learner.save(path)
    data = torch.load(path, weights_only=True)
    rezipped(path, lambda member, raw: (raw, zipfile.ZIP_DEFLATED))
    with pytest.raises(ValueError, match=rf"learner\.pt: not {what} \(its member .* is compressed"):
        loader.load(path, env)
    first = next(iter(data["policy"]))
    torch.save({**data, "policy": {**data["policy"], first: torch.zeros(3)}}, path)
    with pytest.raises(
        ValueError, match=rf"learner\.pt: policy: {re.escape(first)} has shape \(3,\)"
    ):
        loader.load(path, env)
    meta = json.loads(data["metadata"])
    meta["hyperparameters"]["net_arch"] = [2**15, 2**15]  # 4 GiB of float32 weights a network
    torch.save({**data, "metadata": json.dumps(meta)}, path)
    with pytest.raises(ValueError, match=r"hyperparameters: net_arch \[32768, 32768\] needs"):
        loader.load(path, env)
    path.write_bytes(path.read_bytes()[:100])
    with pytest.raises(ValueError, match=rf"learner\.pt: not {what} \(not a torch zip file"):
        loader.load(path, env)


def test_bad_hyperparameters_and_shares_are_named(registry):
    env = cruse_v0.parallel_env()
    with pytest.raises(ValueError, match=r"unknown hyperparameter\(s\) \['gama'\]; .*'gamma'"):
        registry["shared_ppo"](env, gama=0.9)
    with pytest.raises(ValueError, match="n_envs"):
        registry["neural_q"](env, n_envs=0)
    with pytest.raises(ValueError, match="share: a central learner"):
        registry["central_ppo"](env, share="roles")
    with pytest.raises(ValueError, match="greedy_controller: legs"):
        registry["central_ppo"](env).greedy_controller()  # sparse coupling: no per-leg table
    with pytest.raises(ValueError, match="env: its agents or spaces"):
        registry["shared_ppo"](env).learn(kafka_v0.parallel_env(), steps=10)


def hexapod(*args: str, cwd: Path, plugin: Path) -> subprocess.CompletedProcess:
    path = os.pathsep.join([str(plugin), *filter(None, [os.environ.get("PYTHONPATH")])])
    return subprocess.run(
        [sys.executable, "-m", "benchmarks.cli", *args], capture_output=True, text=True,
        cwd=cwd, env={**os.environ, "PYTHONPATH": path}, timeout=300,
    )  # fmt: skip


TINY_EVAL = ["--eval-steps", "40", "--eval-rollouts", "2", "--curve-points", "10"]


@pytest.mark.parametrize("name", ["shared_ppo", "shared_a2c", "neural_q"])
def test_hexapod_train_runs_them_by_name_with_curves(name, plugin, tmp_path):
    result = hexapod(
        "train", "--algo", name, "--env", "Kafka", "--steps", "300", *TINY_EVAL,
        "--out", "run", cwd=tmp_path, plugin=plugin,
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    assert np.isfinite(float(result.stdout.split("greedy_return:")[1].split()[0]))
    curve = list(csv.reader((tmp_path / "run" / "curve.csv").open()))
    assert len(curve) > 2 and (tmp_path / "run" / "controller.json").exists()


def test_hexapod_sweep_runs_them_by_name(plugin, tmp_path):
    result = hexapod(
        "sweep", "--algo", "central_ppo", "shared_a2c", "neural_q", "--env", "Kafka",
        "--n-seeds", "1", "--steps", "200", *TINY_EVAL, "--results", "r.jsonl",
        "--workers", "1", cwd=tmp_path, plugin=plugin,
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    rows = [json.loads(line) for line in (tmp_path / "r.jsonl").read_text().splitlines()]
    assert sorted(row["spec"]["algo"] for row in rows) == ["central_ppo", "neural_q", "shared_a2c"]
