"""A third-party tabular learner, written as a user would from the docs: FMQ (Kapetanakis &
Kudenko 2002; the package's own is agents.fmq, so this one is named ``plugin_fmq``) in a few lines
of its own module, subclassing TabularLearner and writing only its
update. It gets learn, exploration, callbacks, save / load, greedy controllers and learn_seeds
(bit for bit its separate runs), and becomes a learner name everywhere through an entry point of
an installed distribution, the commands included."""

from __future__ import annotations

import importlib.util
import os
import pydoc
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
from matrix_games import climbing_game

from agents.base import TabularLearner, TransitionBatch
from agents.batched import learn_seeds
from agents.episodes import run_episode
from agents.registry import ENTRY_POINT_GROUP, LEARNERS, LearnerRegistry, register_learner
from agents.schedules import LinearSchedule
from hexapod_envs import kafka_v0

FMQ_SOURCE = textwrap.dedent(
    '''
    import numpy as np

    from agents.base import TabularLearner, TransitionBatch
    from hexapod_envs import validation as check


    class FMQ(TabularLearner):
        """Frequency maximum Q: Q-learning that acts greedily on EV = Q + weight * f * r_max,
        f being how often the best reward seen for (s, a) came back."""

        name = "plugin_fmq"
        hyperparameter_names = ("gamma", "alpha", "weight")

        def __init__(self, env, *, alpha=0.1, weight=10.0, **kwargs):
            self.alpha = check.number("alpha", alpha, 0.0, 1.0, low_open=True)
            self.weight = check.number("weight", weight, 0.0)
            super().__init__(env, **kwargs)

        def initial_arrays(self):
            return {key: self.value_array(fill) for key, fill in
                    (("q", 0.0), ("r_max", -np.inf), ("count", 0.0), ("at_max", 0.0))}

        def greedy_actions(self, arrays, rows):
            q, r_max, count, at_max = (arrays[k][rows] for k in ("q", "r_max", "count", "at_max"))
            best = np.where(count > 0, r_max, 0.0) * at_max / np.maximum(count, 1.0)
            return np.argmax(q + self.weight * best, axis=-1)

        def update_batch(self, arrays, batch):
            q, r_max, count, at_max = (arrays[k].ravel() for k in ("q", "r_max", "count", "at_max"))
            at, reward = batch.cells(arrays["q"]), batch.rewards
            at_max[at] = np.where(reward > r_max[at], 1.0, at_max[at] + (reward == r_max[at]))
            r_max[at] = np.maximum(r_max[at], reward)
            count[at] += 1.0
            q[at] += self.alpha * (reward + self.bootstrap(arrays["q"], batch) - q[at])
    '''
)


@pytest.fixture(scope="module")
def plugin(tmp_path_factory) -> Path:
    """A folder holding the user's module ``fmq_plugin`` and an installed distribution's
    metadata that declares it as the learner ``plugin_fmq``."""
    root = tmp_path_factory.mktemp("plugin")
    (root / "fmq_plugin.py").write_text(FMQ_SOURCE)
    info = root / "fmq_plugin-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: fmq-plugin\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text(f"[{ENTRY_POINT_GROUP}]\nplugin_fmq = fmq_plugin:FMQ\n")
    return root


@pytest.fixture(scope="module")
def FMQ(plugin) -> type[TabularLearner]:
    spec = importlib.util.spec_from_file_location("fmq_plugin", plugin / "fmq_plugin.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules["fmq_plugin"] = module
    spec.loader.exec_module(module)
    return module.FMQ


@pytest.fixture
def registry():
    saved = LEARNERS.snapshot()
    yield LEARNERS
    LEARNERS.restore(saved)


def test_the_learner_is_a_few_lines_and_its_contract_is_in_help():
    assert len(FMQ_SOURCE.strip().splitlines()) < 40
    text = pydoc.render_doc(TabularLearner.update_batch, renderer=pydoc.plaintext)
    for promise in ("arrays", "[n_rows * n_runs, ...]", "batch.runs", "TransitionBatch"):
        assert promise in text
    batch = pydoc.render_doc(TransitionBatch, renderer=pydoc.plaintext)
    for field in ("rows", "actions", "rewards", "next_rows", "terminal", "n_runs", "cells"):
        assert field in batch


def test_fmq_solves_the_climbing_game_where_independent_learners_miss_it(FMQ):
    game = climbing_game()
    schedule = LinearSchedule(1.0, 0.0)
    optimal = {"agent_0": 0, "agent_1": 0}  # (a, a) pays 11
    fmq_hits = independent_hits = 0
    for seed in range(10):
        fmq = FMQ(game, seed=seed, exploration=schedule).learn(game, episodes=1000)
        fmq_hits += fmq.act({"agent_0": 0, "agent_1": 0}, explore=False) == optimal
        independent = LEARNERS["independent_q"](game, seed=seed, exploration=schedule)
        independent.learn(game, episodes=1000)
        independent_hits += independent.act({"agent_0": 0, "agent_1": 0}, explore=False) == optimal
    assert fmq_hits == 10 and independent_hits == 0


def test_learn_seeds_batches_it_bit_for_bit(FMQ):
    seeds, budget = [0, 3, 8], {"steps": 205}
    batched = learn_seeds(FMQ, "Kafka", seeds, share="roles", weight=2.0, **budget)
    for seed, got in zip(seeds, batched, strict=True):
        env = kafka_v0.parallel_env()
        want = FMQ(env, share="roles", weight=2.0, seed=seed).learn(env, **budget)
        for key, array in want.arrays.items():
            assert got.arrays[key].tobytes() == array.tobytes(), key
        assert got.rng.bit_generator.state == want.rng.bit_generator.state
        assert (got.num_timesteps, got.num_episodes) == (want.num_timesteps, want.num_episodes)


def test_save_load_and_the_greedy_controller_come_for_free(FMQ, registry, tmp_path):
    register_learner("plugin_fmq", FMQ)
    env = kafka_v0.parallel_env()
    learner = FMQ(env, share="roles", seed=4, alpha=0.5).learn(env, episodes=30)
    learner.save(tmp_path / "fmq.npz")
    loaded = TabularLearner.load(tmp_path / "fmq.npz", env)
    assert type(loaded) is FMQ and loaded.hyperparameters() == learner.hyperparameters()
    controller = loaded.greedy_controller()
    policy = lambda obs: learner.act(obs, explore=False)  # noqa: E731
    assert (
        run_episode(env, controller.act, seed=0).returns == run_episode(env, policy, seed=0).returns
    )
    with pytest.raises(ValueError, match="weight"):
        FMQ(env, weight=-1.0)


def test_an_installed_distribution_declares_it_by_entry_point(plugin, monkeypatch):
    monkeypatch.syspath_prepend(str(plugin))
    registry = LearnerRegistry()
    assert registry.entry("plugin_fmq") == "fmq_plugin:FMQ"  # found, not imported
    assert "plugin_fmq" in registry and registry["plugin_fmq"].name == "plugin_fmq"


def test_the_commands_take_it_by_name(plugin, tmp_path):
    path = os.pathsep.join([str(plugin), *filter(None, [os.environ.get("PYTHONPATH")])])
    out = tmp_path / "run"
    result = subprocess.run(
        [sys.executable, "-m", "benchmarks.cli", "train", "--algo", "plugin_fmq", "--env", "Kafka",
         "--steps", "200", "--learner-option", "share", "roles", "--out", str(out)],
        capture_output=True, text=True, cwd=tmp_path, env={**os.environ, "PYTHONPATH": path},
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    assert (out / "controller.json").exists()
    assert np.isfinite(float(result.stdout.split("greedy_return:")[1].split()[0]))


def test_a_plugin_named_like_a_built_in_neither_breaks_import_nor_replaces_it(tmp_path):
    info = tmp_path / "clash-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: clash\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text(
        f"[{ENTRY_POINT_GROUP}]\ncooperative_q = clash:FMQ\nclash_q = clash:FMQ\n"
    )
    root = Path(__file__).resolve().parents[2]
    path = os.pathsep.join([str(tmp_path), str(root)])
    script = (
        "from agents.registry import LEARNERS, TABULAR_LEARNERS\n"
        "from agents.q_learning import CooperativeQ\n"
        "print(TABULAR_LEARNERS)\n"
        "print(LEARNERS['cooperative_q'] is CooperativeQ, LEARNERS.entry('clash_q'))\n"
    )
    result = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, cwd=tmp_path,
        env={**os.environ, "PYTHONPATH": path},
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    tabular, found = result.stdout.splitlines()
    assert tabular == str(
        ("cooperative_q", "independent_q", "distributed_q", "hysteretic_q", "fmq", "lenient_q")
    )
    assert found == "True clash:FMQ"  # the plugin's other name joins; the built-in stays


def installed(root: Path, name: str, entries: dict[str, str], modules: dict[str, str]) -> dict:
    """A distribution ``name`` installed in ``root`` declaring the learners ``entries`` (name ->
    'module:Class'), with the ``modules`` (name -> source); the environment to run it in."""
    info = root / f"{name}-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {name}\nVersion: 0.1\n")
    lines = "".join(f"{k} = {v}\n" for k, v in entries.items())
    (info / "entry_points.txt").write_text(f"[{ENTRY_POINT_GROUP}]\n{lines}")
    for module, source in modules.items():
        (root / f"{module}.py").write_text(source)
    path = os.pathsep.join([str(root), str(Path(__file__).resolve().parents[2])])
    return {**os.environ, "PYTHONPATH": path}


def hexapod(*args: str, env: dict, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "benchmarks.cli", *args],
        capture_output=True, text=True, cwd=cwd, env=env, timeout=300,
    )  # fmt: skip


def test_a_broken_plugin_is_a_warning_and_an_error_only_when_asked_for(tmp_path):
    env = installed(
        tmp_path, "broken", {"broken_q": "broken_plugin:Q", "cooperative_q": "broken_plugin:Q"},
        {"broken_plugin": "raise RuntimeError('the plug-in is broken')\n"},
    )  # fmt: skip
    for command in ("train", "sweep"):
        result = hexapod(command, "--help", env=env, cwd=tmp_path)
        assert result.returncode == 0 and "Traceback" not in result.stderr, result.stderr
        assert (
            "hexapod: warning: learner 'broken_q': broken_plugin:Q: its module cannot be "
            "imported: RuntimeError: the plug-in is broken" in result.stderr
        )
        assert (
            "hexapod: warning: learner plug-in 'cooperative_q' (broken_plugin:Q) is named "
            "like the learner registered before it" in result.stderr
        )
        assert "broken_q" in result.stdout and "cooperative_q   --episodes" in result.stdout
    asked = hexapod("train", "--algo", "broken_q", "--env", "Kafka", "--steps", "10",
                    "--out", str(tmp_path / "run"), env=env, cwd=tmp_path)  # fmt: skip
    assert asked.returncode == 2 and "Traceback" not in asked.stderr
    assert (
        "error: learner 'broken_q': broken_plugin:Q: its module cannot be imported: "
        "RuntimeError: the plug-in is broken" in asked.stderr.splitlines()[-1]
    )
    built_in = hexapod("train", "--algo", "cooperative_q", "--env", "Kafka", "--steps", "10",
                       "--out", str(tmp_path / "ok"), env=env, cwd=tmp_path)  # fmt: skip
    assert built_in.returncode == 0, built_in.stderr


def handed_back(case: str):
    """What a broken plug-in's ``greedy_controller()`` hands back, by case."""
    from agents.controller import LookupTableController
    from agents.layout import TableLayout
    from benchmarks.sweep.plugins import make_env

    if case == "not a controller":
        return {"L1": 0}
    layout = TableLayout.from_env(climbing_game() if case == "other agents" else
                                  make_env("Kafka", {"zones": 4}))  # fmt: skip
    return LookupTableController(
        layout, {key: np.zeros(layout.table_shape(key)[0], int) for key in layout.tables}
    )


@pytest.mark.parametrize(
    ("case", "message"),
    [
        ("not a controller", "greedy_controller() returned a dict, expected an"),
        ("other agents", "greedy_controller() is for agents ['agent_0', 'agent_1'], the env's are"),
        ("wrong shapes", "greedy_controller()'s table of L1 is 4096 observations x 2 actions, "
                         "the env's L1 has 729 x 2"),
    ],
)  # fmt: skip
def test_a_greedy_controller_of_the_wrong_type_or_shape_is_an_error_naming_the_learner(
    case, message
):
    import re

    from agents.q_learning import CooperativeQ
    from benchmarks.sweep.plugins import greedy_controller

    class Garbage(CooperativeQ):
        def greedy_controller(self):
            return handed_back(case)

    env = kafka_v0.parallel_env()
    with pytest.raises(ValueError, match="^learner 'garbage': " + re.escape(message)):
        greedy_controller("garbage", Garbage(env, seed=0), env)
    assert greedy_controller("ok", CooperativeQ(env, seed=0), env).layout.agents[0] == "L1"
