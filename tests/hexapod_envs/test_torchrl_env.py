"""The batched TorchRL env: its specs, partial resets by mask, every preset on both bodies, bad
input, and steps bit for bit those of TorchRL's PettingZooWrapper over the PettingZoo env."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from torchrl.envs import PettingZooWrapper
from torchrl.envs.utils import check_env_specs

from benchmarks.throughput import torchrl_rows
from hexapod_envs import parallel
from hexapod_envs.observations import observe
from hexapod_envs.torchrl import NumericInfos, make_env

OPTIONS = {"p_fail": 0.2, "slip_std": 0.1, "init": "BCBCBC", "max_cycles": 7}


@pytest.mark.parametrize("env", ["Kafka", "Cruse", "hexapod_envs/HexapodGait-v0", "KafkaPhysics"])
def test_specs_pass_torchrls_check_on_every_body(env):
    torchrl_env = make_env(env, num_envs=3, max_cycles=4)
    check_env_specs(torchrl_env)
    spec = torchrl_env.observation_spec
    assert spec["legs", "observation"].dtype == spec["state"].dtype == torch.float32
    assert torchrl_env.action_spec["legs", "action"].shape == (3, 6)


def test_a_group_map_splits_the_legs_and_a_bad_one_is_named():
    env = make_env("Kafka", 2, group_map={"left": ["L1", "L2", "L3"], "right": ["R1", "R2", "R3"]})
    check_env_specs(env)
    td = env.rollout(3)
    assert td["next", "left", "reward"].shape == (2, 3, 3, 1)
    for bad in ({"left": ["L1"]}, {"a": ["L1", "L2", "L3", "R1", "R2", "R3", "L1"]}, ["L1"]):
        with pytest.raises(ValueError, match="group_map"):
            make_env("Kafka", 2, group_map=bad)
    with pytest.raises(ValueError, match=r"env: expected a preset of \['Kafka'"):
        make_env("Kafkaa")
    with pytest.raises(ValueError, match="num_envs"):
        make_env("Kafka", 0)
    with pytest.raises(ValueError, match="p_fail"):
        make_env("Kafka", 2, p_fail=2.0)
    td = env.reset()
    td["left", "action"] = torch.full((2, 3), 2)  # the cyclic basis has actions 0 and 1
    td["right", "action"] = torch.zeros((2, 3), dtype=torch.int64)
    with pytest.raises(ValueError, match=r"^action: expected integers in \[0, 2\), got values"):
        env.step(td)


def stepped(env_name: str, num_envs: int, seed: int, steps: int):
    """Return ``make_env(env_name)``'s env of ``num_envs`` robots (50-step episodes) seeded
    ``seed`` and ``steps`` random steps on from a reset, and its last tensordict."""
    env = make_env(env_name, num_envs=num_envs, max_cycles=50)
    env.set_seed(seed)
    td = env.reset()
    for _ in range(steps):
        td = env.step_mdp(env.rand_step(td))
    return env, td


def test_partial_resets_reset_only_the_masked_robots():
    env, td = stepped("Cruse", 4, seed=1, steps=5)
    before = env.robots.zones.copy()
    steps = env.robots.steps.copy()
    mask = torch.tensor([True, False, True, False])
    out = env.reset(td.set("_reset", mask[:, None]))
    assert env.robots.steps.tolist() == [0, steps[1], 0, steps[3]]
    np.testing.assert_array_equal(env.robots.zones[[1, 3]], before[[1, 3]])
    padded = np.stack([observe(env.model, env.robots.zones, j, "padded") for j in range(6)], 1)
    np.testing.assert_array_equal(out["legs", "observation"].numpy(), padded)


def test_episodes_end_on_time_and_are_reset_by_rollout():
    env = make_env("Kafka", num_envs=2, max_cycles=3)
    env.set_seed(0)
    td = env.rollout(7, break_when_any_done=False)
    done = td["next", "done"][..., 0]
    assert done[:, [2, 5]].all() and done.sum() == 4
    assert (td["next", "legs", "done"][..., 0] == done[..., None]).all()
    assert td["next", "info", "odometer"].dtype == torch.float32


@pytest.mark.parametrize("seed", [0, 5])
def test_steps_are_bit_identical_to_the_pettingzoo_wrapper(seed):
    """The same seed and actions: identical rewards, observations and dones, with failures and
    slip drawn, over more than one episode (a batch of one draws what the PettingZoo env draws)."""
    actions = torch.from_numpy(np.random.default_rng(seed).integers(0, 2, (20, 6)))
    ours = make_env("Kafka", num_envs=1, **OPTIONS)
    pz = parallel.parallel_env(**{**ours_options(), "obs_type": "padded"})
    wrapped = PettingZooWrapper(NumericInfos(pz), group_map={"legs": pz.possible_agents})
    traces = []
    for env in (ours, wrapped):
        env.set_seed(seed)
        td = env.reset()
        rewards, observations = [], [td["legs", "observation"].reshape(-1, 21).clone()]
        for action in actions:
            td.set(("legs", "action"), action.reshape(env.action_spec["legs", "action"].shape))
            out, td = env.step_and_maybe_reset(td)
            rewards.append(out["next", "legs", "reward"].reshape(-1))
            observations.append(out["next", "legs", "observation"].reshape(-1, 21))
        traces.append((torch.stack(rewards), torch.stack(observations)))
    assert torch.equal(traces[0][0], traces[1][0]) and torch.equal(traces[0][1], traces[1][1])
    assert len(torch.unique(traces[0][0])) > 2  # failures and slip were drawn


def ours_options() -> dict:
    return {**OPTIONS, "zones": 3, "coupling": "full", "basis": "cyclic"}


def test_throughput_rows_on_tiny_budgets():
    rows = torchrl_rows.rows(quick=True)
    assert [r.unit for r in rows] == ["robot-steps/s"] * 3
    assert all(r.value > 0 and r.ratio == r.value / r.floor for r in rows)
    assert rows[0].value == rows[1].value  # make_env's one timing, against two floors
    assert rows[1].ratio < 1  # the env's own work costs something: TorchRL's floor is faster


# -- the body's continuous face -------------------------------------------------------------------
CONTINUOUS_IDS = ["KafkaPhysicsContinuous", "hexapod_envs/CrusePhysicsContinuous-v0"]


@pytest.mark.parametrize("env", CONTINUOUS_IDS)
def test_the_continuous_face_passes_torchrls_check(env):
    torchrl_env = make_env(env, num_envs=2, max_cycles=3)
    check_env_specs(torchrl_env)
    body = torchrl_env.body
    observation = torchrl_env.observation_spec["legs", "observation"]
    assert observation.shape == (2, 6, body.width + 3) and observation.dtype == torch.float32
    action = torchrl_env.action_spec["legs", "action"]
    assert action.shape == (2, 6, 2) and action.dtype == torch.float32
    assert (action.space.low == -1).all() and (action.space.high == 1).all()
    assert torchrl_env.observation_spec["state"].shape == (2, body.state_size)


@pytest.mark.parametrize("preset", ["Kafka", "Cruse"])
def test_the_continuous_face_steps_as_its_pettingzoo_env(preset):
    """A batch of one, the same actions: the PettingZoo continuous env's every reward and every
    leg's observation (the padding zero, the role after it), over more than one episode."""
    from hexapod_envs.physics.continuous import PhysicsContinuousParallelEnv
    from hexapod_envs.presets import DISCRETE_ONLY, PRESETS

    options = {**PRESETS[preset].options(DISCRETE_ONLY), "control_period": 0.06}
    ours = make_env(f"{preset}PhysicsContinuous", num_envs=1, max_cycles=4, **options)
    theirs = PhysicsContinuousParallelEnv(max_cycles=4, **options)
    actions = np.random.default_rng(3).uniform(-1, 1, (9, 6, 2)).astype(np.float32)
    ours.set_seed(3)
    td = ours.reset()
    observations, _ = theirs.reset(seed=3)
    roles = ours.observation_spec["legs", "observation"].shape[-1] - ours.body.width
    for step in range(len(actions) + 1):
        got = td["legs", "observation"][0].numpy()
        for leg, agent in enumerate(theirs.possible_agents):
            size = observations[agent].size
            np.testing.assert_array_equal(got[leg, :size], observations[agent])
            assert not got[leg, size : ours.body.width].any()
            assert got[leg, -roles:].sum() == 1
        if step == len(actions):
            break
        td.set(("legs", "action"), torch.from_numpy(actions[step])[None])
        out, td = ours.step_and_maybe_reset(td)
        stepped = {agent: actions[step][leg] for leg, agent in enumerate(theirs.possible_agents)}
        observations, rewards, _, truncations, _ = theirs.step(stepped)
        reward = out["next", "legs", "reward"][0, :, 0].numpy()
        assert reward.tolist() == [np.float32(rewards[a]) for a in theirs.possible_agents]
        assert bool(out["next", "truncated"][0, 0]) == truncations[theirs.possible_agents[0]]
        if truncations[theirs.possible_agents[0]]:
            observations, _ = theirs.reset()


def test_the_continuous_face_resets_by_mask_and_refuses_bad_input():
    env, td = stepped("KafkaPhysicsContinuous", 3, seed=0, steps=3)
    before = env.state().copy()
    out = env.reset(td.set("_reset", torch.tensor([[False], [True], [False]])))
    assert env.robots.steps.tolist() == [3, 0, 3]
    np.testing.assert_array_equal(out["state"].numpy()[[0, 2]], before[[0, 2]])
    assert not np.array_equal(out["state"].numpy()[1], before[1])
    td.set(("legs", "action"), torch.full((3, 6, 2), float("nan")))
    with pytest.raises(ValueError, match="actions: expected finite numbers"):
        env.step(td)
    with pytest.raises(ValueError, match="basis"):
        make_env("KafkaPhysicsContinuous", basis="cyclic")
    with pytest.raises(ValueError, match="control_period"):
        make_env("KafkaPhysicsContinuous", control_period=0.0051)
    with pytest.raises(ValueError, match=r"'KafkaPhysicsContinuous'"):
        make_env("KafkaContinuous")
