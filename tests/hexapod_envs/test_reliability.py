"""One rule for every env (parallel, AEC, central, vector, batch) on what users give them: reset
options, seeds and actions; option bounds that keep every reward finite; bounded memory over long
runs; the command's --help."""

from __future__ import annotations

import copy
import os
import pickle
import re
import subprocess
import sys
import tracemalloc
import warnings

import numpy as np
import pytest

from hexapod_envs import kafka_physics_v0, parallel, rendering
from hexapod_envs.central import HexapodCentralEnv
from hexapod_envs.config import MAX_CLICKS_PER_STROKE, MAX_FALL_PENALTY, MAX_SLIP_STD
from hexapod_envs.parallel import CACHED, remember
from hexapod_envs.physics.envs import PhysicsBatchEnv, PhysicsCentralEnv, PhysicsVectorEnv
from hexapod_envs.rendering import DIAGRAM_COLUMNS
from hexapod_envs.vector import HexapodBatchEnv, HexapodVectorEnv


def faces(body: str, parallel_env, aec_env, central, vector, batch) -> dict:
    """Name -> maker of each face of one body (vector and batch envs of two robots)."""
    return {
        f"{body}parallel": parallel_env,
        f"{body}aec": aec_env,
        f"{body}central": central,
        f"{body}vector": lambda **options: vector(num_envs=2, **options),
        f"{body}batch": lambda **options: batch(num_envs=2, **options),
    }


ENVS = faces(
    "", parallel.parallel_env, parallel.env, HexapodCentralEnv, HexapodVectorEnv, HexapodBatchEnv
)
every_env = pytest.mark.parametrize("make", ENVS.values(), ids=ENVS.keys())
PHYSICS_ENVS = faces(
    "physics ",
    kafka_physics_v0.parallel_env,
    kafka_physics_v0.env,
    PhysicsCentralEnv,
    PhysicsVectorEnv,
    PhysicsBatchEnv,
)


def step(env, action):
    """Step any of the envs with ``action`` as every leg's (or every robot's joint) action."""
    if isinstance(env, HexapodBatchEnv):
        return env.step(np.broadcast_to(action, (env.num_envs, env.n_legs)).copy())
    if isinstance(env, HexapodVectorEnv):
        return env.step(np.broadcast_to(action, (env.num_envs,)).copy())
    if isinstance(env, HexapodCentralEnv):
        return env.step(action)
    if isinstance(env, parallel.HexapodParallelEnv):
        return env.step(dict.fromkeys(env.agents, action))
    for _ in env.agents:  # AEC: a turn of every agent (the last one steps the robot)
        env.step(action)
    return None


def zones_of(env) -> list:
    if isinstance(env, parallel.HexapodParallelEnv):
        return env.state().tolist()
    if isinstance(env, HexapodCentralEnv):
        return env.robots.zones.tolist()
    if isinstance(env, (HexapodVectorEnv, HexapodBatchEnv)):
        return env.robots.zones.tolist()
    return env.unwrapped.state().tolist()


# -- reset options and seeds -----------------------------------------------------------------------
@every_env
def test_unknown_reset_options_warn_naming_them_once_per_env_and_are_ignored(make):
    env, twin = make(), make()
    twin.reset(seed=0, options={"init": "CBCBCB"})
    with pytest.warns(UserWarning, match=r"^options: unknown key\(s\) \[.inti.\] ignored"):
        env.reset(seed=0, options={"inti": "BCBCBC"})
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        env.reset(seed=0, options={"inti": "BCBCBC", "init": "CBCBCB"})  # warned already
    assert not caught and zones_of(env) == zones_of(twin)  # the known key is taken
    with pytest.warns(UserWarning, match=r"\['seed'\] ignored; the keys are \['init'\]$"):
        env.reset(seed=0, options={"seed": 1})
    with pytest.warns(UserWarning, match="inti"):
        make().reset(seed=0, options={"inti": "BCBCBC"})  # another env warns again


@every_env
@pytest.mark.parametrize("init", ["BCBX", [0, 1], "random!", [0, 1, 2, 0, 1, 5]])
def test_a_bad_reset_init_raises_naming_it_before_anything_is_seeded(make, init):
    env, twin = make(), make()
    env.reset(seed=0)
    with pytest.raises(ValueError, match=re.escape("options['init']")):
        env.reset(seed=7, options={"init": init})
    env.reset(options={"init": "random"})  # the generator seeded with 0 goes on
    twin.reset(seed=0)
    twin.reset(options={"init": "random"})
    assert zones_of(env) == zones_of(twin)


@every_env
@pytest.mark.parametrize("seed", [-1, 1.5, True, "3", 2**70 * -1])
def test_bad_seeds_raise_naming_the_seed(make, seed):
    with pytest.raises(ValueError, match=rf"^seed: expected None or an integer >= 0, got {seed!r}"):
        make().reset(seed=seed)


@every_env
def test_numpy_and_huge_seeds_are_seeds(make):
    env = make(init="random", p_fail=0.5)
    for seed in (np.int64(3), np.uint8(3), 3):
        env.reset(seed=seed)
        first = zones_of(env)
        env.reset(seed=seed)
        assert zones_of(env) == first
    env.reset(seed=2**80)


# -- copies ----------------------------------------------------------------------------------------
def walked(env, steps: int) -> list:
    """The zones and rewards of ``steps`` steps of ``env``, legs alternating their actions."""
    trail = []
    for t in range(steps):
        result = step(env, t % 2)
        reward = env.rewards if result is None else result[1]
        trail.append((zones_of(env), repr(reward)))
    return trail


def round_trips(env):
    yield copy.deepcopy(env)
    yield pickle.loads(pickle.dumps(env))


@pytest.mark.parametrize(
    ("make", "steps"),
    [*((make, 12) for make in ENVS.values()), *((make, 3) for make in PHYSICS_ENVS.values())],
    ids=[*ENVS, *PHYSICS_ENVS],
)
def test_a_copied_or_pickled_env_continues_the_same_trajectory(make, steps):
    env = make(p_fail=0.3)  # every step draws: the copy must carry the generator too
    env.reset(seed=4)
    walked(env, 2)
    copies = list(round_trips(env))
    expected = walked(env, steps)
    for twin in copies:
        assert walked(twin, steps) == expected


@pytest.mark.parametrize(
    "make", [parallel.parallel_env, HexapodCentralEnv], ids=["parallel", "central"]
)
def test_an_env_that_has_drawn_a_picture_copies_and_the_copy_draws_its_own(make):
    env = make(render_mode="rgb_array")
    env.reset(seed=0)
    picture = env.render()
    for twin in round_trips(env):
        assert np.array_equal(twin.render(), picture)


# -- actions ---------------------------------------------------------------------------------------
@every_env
@pytest.mark.parametrize("action", [True, False, np.bool_(True), np.array(True)])
def test_booleans_are_not_actions(make, action):
    env = make()
    env.reset(seed=0)
    with pytest.raises(ValueError, match="action"):
        step(env, action)


@every_env
@pytest.mark.parametrize("dtype", [">i8", ">i2", "<u4", "uint8", "int16", ">u8"])
def test_actions_of_any_integer_dtype_and_byte_order_step_as_ints(make, dtype):
    """The same seed and actions given as Python ints or as arrays of ``dtype``: the same run."""
    runs = []
    for typed in (False, True):
        env = make(p_fail=0.3, init="random")
        env.reset(seed=4)
        trace = []
        for t in range(12):
            action = t % 2
            if typed:
                action = np.array(action, dtype=dtype)
            output = step(env, action)
            trace.append((zones_of(env), repr(output[1]) if isinstance(output, tuple) else None))
        runs.append(trace)
    assert runs[0] == runs[1]


# -- options that keep rewards finite --------------------------------------------------------------
@pytest.mark.parametrize(
    ("option", "largest"),
    [
        ("fall_penalty", MAX_FALL_PENALTY),
        ("slip_std", MAX_SLIP_STD),
        ("clicks_per_stroke", MAX_CLICKS_PER_STROKE),
    ],
)
def test_options_past_their_bound_are_refused(option, largest):
    for value in (1e308, float(np.nextafter(largest, np.inf))):
        with pytest.raises(ValueError, match=rf"^{option}: expected a finite number in"):
            parallel.parallel_env(**{option: value})


@pytest.mark.parametrize("odometer", ["integer", "continuous"])
def test_every_reward_is_finite_at_the_bounds(odometer):
    """The largest penalty, slip and clicks at once, over a batch that falls and walks: no NaN, no
    overflow, rewards as large as the options say."""
    options = {
        "fall_penalty": MAX_FALL_PENALTY,
        "slip_std": MAX_SLIP_STD,
        "clicks_per_stroke": MAX_CLICKS_PER_STROKE,
        "odometer": odometer,
        "init": "random",
    }
    env = HexapodBatchEnv(num_envs=512, **options)
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    falls = 0
    for _ in range(50):
        _, rewards, _, _, infos = env.step(rng.integers(0, 2, size=(512, 6)))
        assert np.isfinite(rewards).all() and np.isfinite(infos["odometer"]).all()
        falls += int(infos["fallen"].sum())
        np.testing.assert_array_equal(rewards[~infos["fallen"]] > -1e12, True)
    assert falls > 0
    single = parallel.parallel_env(**options, max_cycles=200)
    single.reset(seed=1)
    while single.agents:
        _, rewards, *_ = single.step({agent: int(rng.integers(2)) for agent in single.agents})
        assert np.isfinite(rewards["L1"])


# -- bounded memory --------------------------------------------------------------------------------
def test_remember_keeps_the_latest_entries():
    cache: dict[int, int] = {}
    for key in range(CACHED + 10):
        assert remember(cache, key, -key) == -key
    assert len(cache) == CACHED and min(cache) == 10 and cache[CACHED + 9] == -(CACHED + 9)


def grown_bytes(run, warm: int, measured: int) -> int:
    """What ``run(steps)`` leaves allocated over ``measured`` steps after ``warm`` steps (all
    traced, so that what replaces a traced object is set against it)."""
    tracemalloc.start()
    try:
        run(warm)
        before = tracemalloc.get_traced_memory()[0]
        run(measured)
        return tracemalloc.get_traced_memory()[0] - before
    finally:
        tracemalloc.stop()


@pytest.mark.parametrize(
    ("render_mode", "warm", "measured"), [("ansi", 2500, 1000), ("human", 200, 600)]
)
def test_long_rendered_episodes_keep_what_is_drawn(
    render_mode, warm, measured, capsys, monkeypatch
):
    """Only the diagram's columns are kept: unbounded, the steps measured would keep ~100 kB."""
    monkeypatch.setenv("COLUMNS", "60")
    monkeypatch.setattr(rendering, "DIAGRAM_COLUMNS", 64)  # a short diagram, a short test
    env = parallel.parallel_env(render_mode=render_mode, max_cycles=10**6, init="random")
    env.reset(seed=0)
    actions = [dict.fromkeys(env.agents, a) for a in (0, 1)]

    def run(steps: int) -> None:
        for t in range(steps):
            env.step(actions[t % 2])
        capsys.readouterr()

    assert grown_bytes(run, warm, measured) < 32 * 1024
    if render_mode == "ansi":
        label, columns = env.render().splitlines()[0].split()
        assert label == "L1" and len(columns) == 64  # the episode's latest steps
        assert columns[-1] == env.model.discretization.names[env.state()[0]]
    assert DIAGRAM_COLUMNS >= 1000  # the real diagrams are as wide as a long episode's


def test_the_parallel_env_caches_are_bounded(monkeypatch):
    """A robot with far more joint states and action dicts than the caches hold (4 pairs, goto:
    6561 of each), a new state and new actions at every step: no growth."""
    monkeypatch.setattr(parallel, "CACHED", 64)
    env = parallel.parallel_env(n_pairs=4, basis="goto", init="random", max_cycles=1)
    rng = np.random.default_rng(0)
    legs = rng.integers(0, 3, size=(2000, 8)).tolist()
    actions = [dict(zip(env.possible_agents, row, strict=True)) for row in legs]

    def run(steps: int) -> None:
        for t in range(steps):
            env.reset()
            env.step(actions[t % len(actions)])

    env.reset(seed=0)
    assert grown_bytes(run, 300, 1500) < 256 * 1024  # kept: several kB a step
    assert CACHED >= 4096  # the real caches hold every state of the paper's robots


# -- the command -----------------------------------------------------------------------------------
def test_python_m_hexapod_envs_help():
    def run(*args: str) -> subprocess.CompletedProcess:
        return subprocess.run(
            [sys.executable, "-m", "hexapod_envs", *args],
            capture_output=True,
            text=True,
            env=os.environ,
            timeout=120,
        )

    shown = run("--help")
    assert shown.returncode == 0 and shown.stdout.startswith("usage: python -m hexapod_envs")
    assert "hexapod --help" in shown.stdout and "README" in shown.stdout
    assert "clicks/step" not in shown.stdout  # the help only, not the figures
    wrong = run("--bogus")
    assert wrong.returncode == 2 and "unrecognized arguments: --bogus" in wrong.stderr
