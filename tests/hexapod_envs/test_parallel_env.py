"""The PettingZoo environments: the official checkers over every preset and variant, determinism
over many steps, the paper's reference gaits stepped through the env, every bad input, and the
symmetry that lets mirrored legs share one controller."""

import re
import warnings
from functools import partial

import numpy as np
import pettingzoo
import pettingzoo.test as pzt
import pytest
from checkers import DESIGNED_ADVICE, NAMING_ADVICE, PROBE_ADVICE, pettingzoo_checkers_advice
from gymnasium.utils.env_checker import data_equivalence

from hexapod_envs import cruse_v0, hexapod_gait_v0, kafka_v0, parallel
from hexapod_envs.model import HexapodModel
from hexapod_envs.observations import observe
from hexapod_envs.parallel import HexapodParallelEnv
from hexapod_envs.presets import PRESETS
from hexapod_envs.registration import PETTINGZOO_MODULES, pettingzoo_id, register_pettingzoo_envs

_SIDE, _RANK = np.repeat([0, 1], 3), np.tile(np.arange(3), 2)
IPSILATERAL_CHAIN = (_SIDE[:, None] == _SIDE[None, :]) & (
    np.abs(_RANK[:, None] - _RANK[None, :]) <= 1
)
"""A custom coupling: each leg sees itself and its ipsilateral neighbours only."""

LEGS = ["L1", "L2", "L3", "R1", "R2", "R3"]
MODULES = [kafka_v0, cruse_v0, hexapod_gait_v0]
VARIANTS = [
    {"n_pairs": 2},
    {"n_pairs": 4, "coupling": "sparse"},
    {"zones": 4},
    {"basis": "goto"},
    {"basis": "goto", "zones": 4, "coupling": "sparse"},
    {"coupling": "sparse"},
    {"coupling": "full"},
    {"coupling": IPSILATERAL_CHAIN},
    {"obs_type": "multidiscrete", "coupling": "sparse"},
    {"obs_type": "index", "coupling": "sparse"},
    {"obs_type": "onehot", "zones": 4},
    {"obs_type": "padded", "zones": 4, "coupling": "sparse"},
    {"p_fail": 0.2},
    {"faults": {"L2": "stuck"}},
    {"faults": {"R1": "lifted", "L3": "stuck"}, "zones": 4},
    {"slip_std": 0.1},
    {"odometer": "integer", "slip_std": 0.05},
    {"terminate_on_fall": True},
]
CASES = [pytest.param(m.parallel_env, m.env, id=m.__name__.rsplit(".", 1)[-1]) for m in MODULES]
CASES += [
    pytest.param(
        partial(parallel.parallel_env, **kw), partial(parallel.env, **kw), id=f"variant{i}"
    )
    for i, kw in enumerate(VARIANTS)
]


def moves_to(env: HexapodParallelEnv, target: str) -> dict[str, int]:
    """The cyclic-basis actions that take the env's robot to the joint zones ``target``."""
    goal = env.model.discretization.parse(target, env.model.n_legs)
    return dict(zip(env.possible_agents, (goal != env.state()).astype(int).tolist(), strict=True))


# -- the official checkers -------------------------------------------------------------------------
@pytest.mark.parametrize(("make_parallel", "make_aec"), CASES)
def test_pettingzoo_checkers(make_parallel, make_aec):
    advice = pettingzoo_checkers_advice(make_parallel, make_aec)
    assert {NAMING_ADVICE, PROBE_ADVICE} <= advice <= DESIGNED_ADVICE


@pytest.mark.parametrize("module", [*MODULES, parallel], ids=lambda m: m.__name__)
def test_max_cycles(module):
    pzt.max_cycles_test(module)


# -- determinism -----------------------------------------------------------------------------------
def _rollout(seed: int, steps: int = 600) -> list:
    env = parallel.parallel_env(p_fail=0.2, slip_std=0.2, max_cycles=steps, init="random")
    actions = np.random.default_rng(99).integers(0, env.model.n_actions, size=(steps, 6))
    trace = [env.reset(seed=seed)]
    for row in actions:
        trace.append(env.step(dict(zip(env.agents, row.tolist(), strict=True))))
    assert not env.agents  # truncated after exactly `steps` steps
    return trace


def test_parallel_env_is_deterministic_over_many_steps():
    first, again, other = _rollout(5), _rollout(5), _rollout(6)
    assert len(first) == 601
    for a, b in zip(first, again, strict=True):
        assert data_equivalence(a, b)
    assert not all(data_equivalence(a, b) for a, b in zip(first, other, strict=True))
    rewards = np.array([step[1]["L1"] for step in first[1:]])
    assert len(np.unique(rewards)) > 50  # the slip noise is drawn (without it: a few values)


@pytest.mark.parametrize("obs_type", ["multidiscrete", "onehot", "index", "padded"])
def test_observations_are_read_only_and_the_dicts_fresh(obs_type):
    env = parallel.parallel_env(init="BCBCBC", obs_type=obs_type)
    first, infos = env.reset(seed=0)
    again, infos_again = env.reset(seed=0)
    assert first is not again and infos is not infos_again and infos["L1"] is not infos["R1"]
    for agent, observation in first.items():
        np.testing.assert_array_equal(observation, again[agent])
        assert env.observation_space(agent).contains(observation)
        if obs_type != "index":
            with pytest.raises(ValueError, match="read-only"):
                observation[0] = 1
    first.clear()
    infos["L1"]["zones"] = "changed"
    step = env.step(dict.fromkeys(env.agents, 0))  # every leg stays: the same joint state
    for agent, observation in step[0].items():
        np.testing.assert_array_equal(observation, again[agent])
    assert step[4]["L1"]["zones"] == "BCBCBC"


def test_reset_without_seed_continues_the_generator():
    env = parallel.parallel_env(init="random")
    starts = [env.reset(seed=3)[1]["L1"]["zones"]]
    starts += [env.reset()[1]["L1"]["zones"] for _ in range(20)]
    assert env.reset(seed=3)[1]["L1"]["zones"] == starts[0]
    assert len(set(starts)) > 1


@pytest.mark.parametrize(
    "kwargs", [{}, {"zones": 4, "coupling": "sparse"}, {"n_pairs": 2, "basis": "goto"}]
)
def test_steps_agree_with_the_compiled_tables(kwargs):
    """The env is a thin adapter: every step matches the joint tables of its model."""
    env = parallel.parallel_env(max_cycles=400, **kwargs)
    model, tables = env.model, env.model.tables
    rng = np.random.default_rng(1)
    _, infos = env.reset(seed=1)
    odometer = 0.0
    while env.agents:
        state = model.encode_state(env.state())
        action = rng.integers(0, model.n_actions, model.n_legs)
        _, rewards, _, _, infos = env.step(dict(zip(env.agents, action.tolist(), strict=True)))
        joint = model.encode_action(action)
        clicks, fallen = tables.clicks[state, joint], tables.fallen[state, joint]
        odometer += clicks
        assert model.encode_state(env.state()) == tables.next_state[state, joint]
        assert infos["R2"]["fallen"] == fallen
        assert infos["R2"]["displacement"] == pytest.approx(clicks, abs=1e-5)
        assert infos["R2"]["odometer"] == pytest.approx(odometer, abs=1e-3)
        assert set(rewards.values()) == {rewards["L1"]}  # shared reward
        assert rewards["L1"] == pytest.approx(clicks - model.fall_clicks * fallen, abs=1e-5)


# -- the paper's reference gaits -------------------------------------------------------------------
def test_kafka_tripod_gives_12_0_12_0_and_returns_60():
    env = kafka_v0.parallel_env()
    _, infos = env.reset(seed=0)
    assert infos["L1"]["zones"] == "BCBCBC"
    cycle = ["CACACA", "CBCBCB", "ACACAC", "BCBCBC"]
    rewards, truncations = [], {}
    for t in range(10):
        _, r, terminations, truncations, infos = env.step(moves_to(env, cycle[t % 4]))
        assert infos["L1"]["zones"] == cycle[t % 4] and not infos["L1"]["fallen"]
        assert not any(terminations.values())
        rewards.append(r["L1"])
    assert rewards[:4] == pytest.approx([12, 0, 12, 0])
    assert sum(rewards) == pytest.approx(60)
    assert all(truncations.values()) and env.agents == []


def test_cruse_abddcc_tripod_walks_4_clicks_per_step():
    """One tripod {L1, R2, L3} cycles ABDDCC while the other {R1, L2, R3} cycles DCCABD."""
    first, second = "ABDDCC", "DCCABD"
    columns = [
        "".join((first if leg in ("L1", "R2", "L3") else second)[t % 6] for leg in LEGS)
        for t in range(61)
    ]
    env = cruse_v0.parallel_env(max_cycles=60)
    env.reset(seed=0, options={"init": columns[0]})
    total = 0.0
    for column in columns[1:]:
        _, rewards, _, _, infos = env.step(moves_to(env, column))
        assert infos["L1"]["zones"] == column and not infos["L1"]["fallen"]
        total += rewards["L1"]
    assert total / 60 == pytest.approx(4.0)


# -- bad input -------------------------------------------------------------------------------------
BAD_OPTIONS = [
    ("n_pairs", 1),
    ("n_pairs", True),
    ("zones", 5),
    ("basis", "walk"),
    ("coupling", "ring"),
    ("coupling", np.ones((5, 5), dtype=bool)),
    ("coupling", ~np.eye(6, dtype=bool)),
    ("obs_type", "image"),
    ("init", "BCB"),
    ("init", "BCBCBX"),
    ("init", [0, 1, 2, 0, 1, 3]),
    ("p_fail", 1.5),
    ("p_fail", "0.1"),
    ("faults", {"L9": "stuck"}),
    ("faults", {"L1": "broken"}),
    ("fall_penalty", -1.0),
    ("clicks_per_stroke", 0),
    ("terminate_on_fall", "yes"),
    ("slip_std", -0.1),
    ("odometer", "rounded"),
    ("max_cycles", 0),
    ("max_cycles", 2.5),
    ("render_mode", "rgb"),
]


@pytest.mark.parametrize(("option", "value"), BAD_OPTIONS, ids=lambda v: repr(v)[:20])
def test_bad_option_raises_naming_it(option, value):
    with pytest.raises(ValueError, match=re.escape(option)):
        parallel.parallel_env(**{option: value})


def test_unknown_option_raises():
    with pytest.raises(ValueError, match="n_legs"):
        parallel.parallel_env(n_legs=6)


@pytest.mark.parametrize("init", ["BCBC", "random!", np.array([0, 1, 2, 0, 1, 5]), 3])
def test_bad_reset_init_raises(init):
    env = parallel.parallel_env()
    with pytest.raises(ValueError, match=re.escape("options['init']")):
        env.reset(options={"init": init})


def test_reset_init_option_is_for_one_episode():
    env = kafka_v0.parallel_env()
    assert env.reset(options={"init": "CACACA"})[1]["R3"]["zones"] == "CACACA"
    assert env.reset(options={"init": [2, 0, 2, 0, 2, 0]})[1]["R3"]["zones"] == "CACACA"
    assert env.reset()[1]["R3"]["zones"] == "BCBCBC"
    with pytest.raises(ValueError, match="options"):
        env.reset(options=["init"])
    with pytest.warns(UserWarning, match="inti"):  # ignored: the configured start
        assert env.reset(options={"inti": "CACACA"})[1]["R3"]["zones"] == "BCBCBC"


def _started(**kwargs) -> HexapodParallelEnv:
    env = kafka_v0.parallel_env(**kwargs)
    env.reset(seed=0)
    return env


ALL_STAY = dict.fromkeys(LEGS, 0)


@pytest.mark.parametrize(
    ("actions", "message"),
    [
        ({k: v for k, v in ALL_STAY.items() if k != "L2"}, r"no action .*'L2'"),
        ({**ALL_STAY, "L4": 0}, r"unknown agent.*'L4'"),
        ({**ALL_STAY, "R1": 2}, r"actions\['R1'\].*\[0, 2\).*got 2"),
        ({**ALL_STAY, "R1": -1}, r"actions\['R1'\].*got -1"),
        ({**ALL_STAY, "L3": 0.0}, r"actions\['L3'\].*got 0\.0"),
        ({**ALL_STAY, "L3": True}, r"actions\['L3'\].*got True"),
        ({**ALL_STAY, "L3": "1"}, r"actions\['L3'\].*got '1'"),
        ({**ALL_STAY, "L3": None}, r"actions\['L3'\].*got None"),
        ({**ALL_STAY, "L3": np.array([1])}, r"actions\['L3'\]"),
        ([0] * 6, "expected a dict"),
    ],
)
def test_bad_actions_raise_naming_agent_and_value(actions, message):
    env = _started()
    with pytest.raises(ValueError, match=message):
        env.step(actions)
    assert env.state().tolist() == [1, 2, 1, 2, 1, 2]  # nothing moved


def test_a_known_action_dict_is_checked_like_a_new_one():
    """The joint actions of int dicts are kept; equal values of other types (True == 1, 1.0 == 1)
    are still refused, the seen dict is still its joint action."""
    env = _started()
    ones = dict.fromkeys(LEGS, 1)
    env.step(ones)
    for value in (True, 1.0, np.float64(1)):
        with pytest.raises(ValueError, match=r"actions\['L1'\]"):
            env.step({**ones, "L1": value})
    env.reset(seed=0)
    env.step(ones)
    assert env.model.discretization.format(env.state()) == "CACACA"


def test_numpy_integer_actions_are_accepted():
    env = _started()
    env.step({k: np.int32(1) for k in ALL_STAY} | {"L1": np.array(0)})
    assert env.model.discretization.format(env.state()) == "BACACA"


def test_step_before_reset_and_after_the_end_raise():
    env = kafka_v0.parallel_env(max_cycles=2)
    with pytest.raises(RuntimeError, match="reset"):
        env.step(ALL_STAY)
    env.reset(seed=0)
    env.step(ALL_STAY)
    _, _, _, truncations, _ = env.step(ALL_STAY)
    assert all(truncations.values()) and env.agents == []
    with pytest.raises(RuntimeError, match="ended"):
        env.step(ALL_STAY)


def test_terminate_on_fall_ends_the_episode():
    all_lift = dict.fromkeys(LEGS, 1)  # from CACACA every foot leaves the ground
    env = _started(terminate_on_fall=True, init="CACACA")
    _, rewards, terminations, truncations, infos = env.step(all_lift)
    assert infos["L1"]["fallen"] and rewards["L1"] == -12.0 and infos["L1"]["odometer"] == 0.0
    assert all(terminations.values()) and not any(truncations.values()) and env.agents == []
    env = _started(init="CACACA")  # the default: a fall is reported and the episode goes on
    _, _, terminations, _, infos = env.step(all_lift)
    assert infos["L1"]["fallen"] and not any(terminations.values()) and len(env.agents) == 6


def test_faulty_legs_stay_agents_and_ignore_actions():
    env = parallel.parallel_env(zones=4, faults={"L2": "stuck", "R3": "lifted"}, max_cycles=200)
    env.reset(seed=2)
    assert env.agents == env.possible_agents
    stuck = env.state()[1]
    rng = np.random.default_rng(0)
    while env.agents:
        env.step(dict(zip(env.agents, rng.integers(0, 2, 6).tolist(), strict=True)))
        assert env.state()[1] == stuck and env.state()[5] == 0  # A, the first airborne zone


# -- spaces, state, roles, symmetry ----------------------------------------------------------------
def test_spaces_state_and_metadata():
    env = parallel.parallel_env(zones=4, basis="goto", coupling="sparse", obs_type="index")
    assert env.metadata["name"] == "hexapod_gait_v0" and env.metadata["is_parallelizable"]
    assert cruse_v0.parallel_env().metadata["name"] == "cruse_v0"
    assert env.action_space("L2").n == 4
    assert [env.observation_space(a).n for a in env.possible_agents] == [64, 256, 64] * 2
    assert env.observation_space("L1") is env.observation_space("L1")
    with pytest.raises(ValueError, match="'L9'"):
        env.observation_space("L9")
    obs, infos = env.reset(seed=4)
    state = env.state()
    assert env.state_space.contains(state) and env.state_space.nvec.tolist() == [4] * 6
    assert env.model.discretization.format(state) == infos["L1"]["zones"]
    state[:] = 0  # a copy: the env is untouched
    assert env.model.discretization.format(env.state()) == infos["L1"]["zones"]
    assert all(env.observation_space(a).contains(o) for a, o in obs.items())


@pytest.mark.parametrize(
    ("n_pairs", "roles"),
    [
        (2, ["front", "rear"]),
        (3, ["front", "centre", "rear"]),
        (4, ["front", "centre", "centre", "rear"]),
    ],
)
def test_roles_and_mirror_pairs(n_pairs, roles):
    env = parallel.parallel_env(n_pairs=n_pairs)
    assert env.possible_agents == [f"{s}{k}" for s in "LR" for k in range(1, n_pairs + 1)]
    assert env.roles == {f"{s}{k}": roles[k - 1] for s in "LR" for k in range(1, n_pairs + 1)}
    assert list(env.mirror_pairs) == [(f"L{k}", f"R{k}") for k in range(1, n_pairs + 1)]
    assert isinstance(env.model, HexapodModel)


@pytest.mark.parametrize("obs_type", ["multidiscrete", "index", "onehot", "padded"])
@pytest.mark.parametrize(
    "kwargs",
    [
        {"coupling": "full"},
        {"coupling": "sparse", "zones": 4},
        {"coupling": IPSILATERAL_CHAIN},
        {"coupling": "sparse", "n_pairs": 2},
        {"coupling": "sparse", "n_pairs": 4},
    ],
    ids=["full", "sparse4", "custom", "sparse-2pairs", "sparse-4pairs"],
)
def test_mirroring_the_robot_maps_each_observation_to_its_partner(obs_type, kwargs):
    env = parallel.parallel_env(obs_type=obs_type, **kwargs)
    legs = env.possible_agents
    partner = {a: b for pair in env.mirror_pairs for a, b in (pair, pair[::-1])}
    mirror = [legs.index(partner[leg]) for leg in legs]
    states = np.random.default_rng(0).integers(0, env.model.n_zones, size=(100, len(legs)))
    for zones in states:
        obs, _ = env.reset(options={"init": zones})
        mirrored, _ = env.reset(options={"init": zones[mirror]})
        for leg in legs:
            assert np.array_equal(mirrored[partner[leg]], obs[leg])


@pytest.mark.parametrize("n_pairs", [2, 3, 4])
def test_padded_observations_give_every_leg_one_space_and_say_its_role(n_pairs):
    """Sparse coupling: legs see 3 or 4 legs, yet every padded space is the same; each
    observation is the leg's one-hot view, zero padding, then its role."""
    env = cruse_v0.parallel_env(obs_type="padded", n_pairs=n_pairs)
    model, legs = env.model, env.possible_agents
    assert all(env.observation_space(leg) == env.observation_space(legs[0]) for leg in legs)
    widest, zones = int(model.obs_sizes.max()), model.n_zones
    states = np.random.default_rng(1).integers(0, zones, size=(50, len(legs)))
    for state in states:
        padded, _ = env.reset(options={"init": state})
        onehot = {leg: observe(model, state[None], i, "onehot")[0] for i, leg in enumerate(legs)}
        for leg in legs:
            width = onehot[leg].size
            np.testing.assert_array_equal(padded[leg][:width], onehot[leg])
            assert not padded[leg][width : widest * zones].any()
            role = padded[leg][widest * zones :]
            assert role.tolist() == [
                float(env.roles[leg] == r) for r in ("front", "centre", "rear")
            ]


# -- registration ----------------------------------------------------------------------------------
@pytest.mark.parametrize("preset", list(PETTINGZOO_MODULES))
def test_registered_in_pettingzoo(preset):
    env_id = pettingzoo_id(preset)
    par = pettingzoo.make("parallel", env_id)
    assert isinstance(par, HexapodParallelEnv) and par.max_cycles == PRESETS[preset].max_cycles
    assert par.config.init == PRESETS[preset].kwargs.get("init", "random")
    aec = pettingzoo.make("aec", env_id, max_cycles=3)
    assert isinstance(aec, pettingzoo.AECEnv) and aec.unwrapped.max_cycles == 3
    short = pettingzoo.make("parallel", env_id, max_cycles=3, p_fail=0.1)
    short.reset(seed=0)
    for _ in range(3):
        short.step(dict.fromkeys(short.agents, 1))
    assert short.agents == [] and short.config.p_fail == 0.1


def test_registration_is_idempotent():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        register_pettingzoo_envs()
        register_pettingzoo_envs()


def test_preset_kwargs_are_defaults_the_user_overrides():
    env = kafka_v0.parallel_env(init="CBCBCB", p_fail=0.5)
    assert env.config.init == "CBCBCB" and env.config.p_fail == 0.5 and env.max_cycles == 10
    assert env.config.zones == 3 and env.config.coupling == "full"
    assert cruse_v0.parallel_env(max_cycles=7).max_cycles == 7
    assert cruse_v0.parallel_env().config.coupling == "sparse"


@pytest.mark.parametrize(("n_pairs", "start"), [(2, "BCCB"), (3, "BCBCBC"), (4, "BCBCCBCB")])
def test_a_presets_start_follows_n_pairs(n_pairs, start):
    """Kafka's BCBCBC is a pattern: each leg in the other zone from its partner and from its
    neighbours on its side, for any number of pairs, in every API of the preset."""
    env = kafka_v0.parallel_env(n_pairs=n_pairs)
    assert env.config.init == start and env.reset(seed=0)[1]["L1"]["zones"] == start
    aec = kafka_v0.env(n_pairs=n_pairs)
    aec.reset(seed=0)
    assert aec.unwrapped.config.init == start
    assert pettingzoo.make("parallel", pettingzoo_id("Kafka"), n_pairs=n_pairs).config.init == start
    zones = np.array(list(start)).reshape(2, n_pairs)  # [side, rank]
    assert (zones[0] != zones[1]).all() and (zones[:, 1:] != zones[:, :-1]).all()


def test_a_start_the_user_gives_is_taken_as_it_is():
    assert kafka_v0.parallel_env(n_pairs=2, init="BBBB").config.init == "BBBB"
    assert kafka_v0.parallel_env(n_pairs=2, init="random").config.init == "random"
    with pytest.raises(ValueError, match=r"init: expected 4 zone letters.*'BCBCBC'"):
        kafka_v0.parallel_env(n_pairs=2, init="BCBCBC")
