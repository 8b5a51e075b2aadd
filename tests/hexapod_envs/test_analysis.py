"""The exact analysis (docs/design.md §3) and every reference figure of docs/design.md §7."""

from __future__ import annotations

import numpy as np
import pytest

from hexapod_envs import analysis
from hexapod_envs.__main__ import main
from hexapod_envs.analysis.portrait import radial_layout
from hexapod_envs.config import HexapodConfig
from hexapod_envs.model import HexapodModel
from hexapod_envs.observations import observe
from hexapod_envs.presets import PRESETS
from hexapod_envs.simulator import RobotBatch
from hexapod_envs.zones import Discretization


def make(**kwargs) -> HexapodModel:
    return HexapodModel(HexapodConfig(**kwargs))


@pytest.fixture(scope="module")
def kafka() -> HexapodModel:
    return make(**PRESETS["Kafka"].kwargs)


@pytest.fixture(scope="module")
def cruse() -> HexapodModel:
    return make(**PRESETS["Cruse"].kwargs)


@pytest.fixture(scope="module")
def kafka_solution(kafka):
    return analysis.solve_average_reward(kafka)


def names(model: HexapodModel, states) -> list[str]:
    return [model.discretization.format(z) for z in model.decode_state(np.asarray(states))]


def stay_joint_action(model: HexapodModel) -> np.ndarray:
    """``[S]`` the joint action that keeps every leg where it is."""
    return model.encode_action(model.stay_action[model.decode_state(np.arange(model.n_states))])


# -- docs/design.md §7: the reference figures -----------------------------------------------
def test_kafka_optimum_is_6_clicks_per_step_by_the_tripod(kafka, kafka_solution):
    np.testing.assert_allclose(kafka_solution.gain, 6.0, atol=1e-6)
    assert analysis.optimal_gain(kafka) == pytest.approx(6.0, abs=1e-6)
    f = analysis.successors(kafka, kafka_solution.policy)
    cycle = analysis.cycle_from(f, int(kafka.encode_state(kafka.parse_init("BCBCBC"))))
    assert names(kafka, cycle) == ["BCBCBC", "CACACA", "CBCBCB", "ACACAC"]
    report = analysis.classify_cycle(kafka, cycle)
    assert (report.period, report.falls, report.is_tripod) == (4, 0, True)
    assert report.speed == pytest.approx(6.0)


def test_best_ten_step_return_from_bcbcbc_is_60(kafka):
    assert analysis.best_return(kafka, "BCBCBC", 10) == pytest.approx(60.0)
    assert analysis.best_return(kafka, None, 10) == pytest.approx(60.0)  # Kafka's init
    assert analysis.best_return(kafka, "BCBCBC", 0) == 0.0


def test_cruse_optimum_is_4_clicks_per_step_reached_by_the_abddcc_tripod(cruse):
    solution = analysis.solve_average_reward(cruse)
    np.testing.assert_allclose(solution.gain, 4.0, atol=1e-6)
    tripod = analysis.tripod_cycle(cruse)
    report = analysis.classify_cycle(cruse, tripod)
    assert report.reward_per_step == pytest.approx(4.0)
    assert report.is_tripod and report.falls == 0


def test_without_fall_penalty_the_optimum_is_a_falling_gait_of_8(kafka):
    model = make(**{**PRESETS["Kafka"].kwargs, "fall_penalty": 0.0})
    solution = analysis.solve_average_reward(model)
    np.testing.assert_allclose(solution.gain, 8.0, atol=1e-6)
    cycle = analysis.cycle_from(analysis.successors(model, solution.policy), 0)
    report = analysis.classify_cycle(model, cycle)
    assert report.period == 3 and report.falls > 0 and not report.is_tripod
    assert report.speed == pytest.approx(8.0)
    assert analysis.classify_cycle(kafka, cycle).reward_per_step < 6.0  # with the penalty: worse


def test_symmetry_bound_is_4032_of_4096(cruse):
    symmetric = analysis.symmetric_states(cruse)
    assert symmetric.size == 64
    assert analysis.symmetry_bound(cruse) == 4032 / 4096 == 0.984375
    np.testing.assert_array_equal(analysis.mirror_state(cruse, symmetric), symmetric)
    assert not np.isin(analysis.tripod_cycle(cruse), symmetric).any()


# -- dynamic programming ---------------------------------------------------------------------------
def test_gain_decreases_as_p_fail_grows(kafka):
    p_values = [0.0, 0.05, 0.1, 0.2, 0.4, 0.7, 0.9]
    gains = [analysis.optimal_gain(kafka, p_fail=p) for p in p_values]
    assert gains[0] == pytest.approx(6.0, abs=1e-6)
    assert np.all(np.diff(gains) < 0)


def test_p_fail_one_earns_the_stand_still_value():
    model = make(zones=4, coupling="sparse")
    solution = analysis.solve_average_reward(model, p_fail=1.0)
    stay = stay_joint_action(model)
    states = np.arange(model.n_states)
    standing = -model.fall_clicks * model.tables.fallen[states, stay]
    np.testing.assert_allclose(solution.gain, standing, atol=1e-6)
    assert set(np.unique(standing)) == {0.0, -model.fall_clicks}


@pytest.mark.parametrize("kwargs", [{"zones": 3}, {"zones": 3, "basis": "goto", "n_pairs": 2}])
def test_expected_reward_is_the_average_over_failure_masks(kwargs):
    model = make(**kwargs)
    p = 0.3
    reward = analysis.expected_reward(model, p)
    rng = np.random.default_rng(0)
    s = rng.integers(0, model.n_states, 200)
    a = rng.integers(0, model.n_joint_actions, 200)
    zones, actions = model.decode_state(s), model.decode_action(a)
    masks = ((np.arange(2**model.n_legs)[:, None] >> np.arange(model.n_legs)) & 1).astype(bool)
    total = np.zeros(len(s))
    for mask in masks:
        _, strokes, fallen = model.step(zones, actions, np.broadcast_to(mask, zones.shape))
        weight = np.prod(np.where(mask, p, 1 - p))
        total += weight * (model.clicks(strokes) - model.fall_clicks * fallen)
    np.testing.assert_allclose(reward[s, a], total, atol=1e-5)


def test_the_noisy_optimum_is_what_the_simulator_earns(kafka):
    p = 0.2
    solution = analysis.solve_average_reward(kafka, p_fail=p)
    noisy = make(**{**PRESETS["Kafka"].kwargs, "p_fail": p})
    assert analysis.optimal_gain(noisy) == pytest.approx(solution.gain[0])
    robots = RobotBatch(noisy, 2000)
    rng = np.random.default_rng(1)
    robots.reset(rng)
    rewards = []
    for _ in range(300):
        joint = solution.policy[noisy.encode_state(robots.zones)]
        rewards.append(robots.step(noisy.decode_action(joint), rng).reward)
    per_robot = np.mean(rewards[50:], axis=0)
    assert per_robot.mean() == pytest.approx(solution.gain.mean(), abs=0.05)


def test_multichain_gain_of_a_stuck_leg_matches_the_policy_cycles():
    model = make(zones=3, faults={"L2": "stuck"})
    solution = analysis.solve_average_reward(model)
    assert np.ptp(solution.gain) > 1.0  # the stuck leg's zone fixes the class, and the speed
    cycle_id, cycles = analysis.limit_cycles(analysis.successors(model, solution.policy))
    per_cycle = np.array([analysis.classify_cycle(model, c).reward_per_step for c in cycles])
    np.testing.assert_allclose(solution.gain, per_cycle[cycle_id], atol=1e-6)
    horizon = 400
    for s0 in (0, 100, 500):
        average = analysis.best_return(model, s0, horizon) / horizon
        assert average == pytest.approx(solution.gain[s0], abs=0.1)


def test_ties_are_broken_for_reward_earlier(kafka, kafka_solution):
    s0 = int(kafka.encode_state(kafka.parse_init("BCBCBC")))
    assert kafka_solution.ties[s0] == 1
    assert (kafka_solution.ties > 1).any()  # other states keep exact ties: lowest index wins
    bias = kafka_solution.bias
    f = analysis.successors(kafka, kafka_solution.policy)
    cycle = analysis.cycle_from(f, s0)
    # the bias of the optimal cycle averages to zero along it (it is the Cesaro-normalised bias)
    assert bias[cycle].mean() == pytest.approx(0.0, abs=1e-6)


def test_the_solution_gives_its_gain_from_a_start(kafka, kafka_solution):
    assert kafka_solution.gain_from("BCBCBC") == pytest.approx(6.0, abs=1e-6)
    assert kafka_solution.gain_from(None) == kafka_solution.gain_from("BCBCBC")  # Kafka's init
    assert kafka_solution.gain_from("random") == pytest.approx(kafka_solution.gain.mean())
    assert kafka_solution.gain_from(5) == kafka_solution.gain[5]
    stuck = analysis.solve_average_reward(make(zones=3, faults={"L2": "stuck"}))
    assert stuck.max_gain == stuck.gain.max() > stuck.gain_from("random")
    with pytest.raises(ValueError, match="s0"):
        kafka_solution.gain_from("BCBCB")


def test_four_pairs_are_solved_exactly():
    """4 pairs, 3 zones: 6561 states x 256 joint actions, past the environments' own tables."""
    model = make(n_pairs=4, zones=3)
    assert not model.compilable and analysis.solvable(model)
    solution = analysis.solve_average_reward(model)
    np.testing.assert_allclose(solution.gain, 10.0, atol=1e-6)
    assert analysis.best_return(model, "BCBCBCBC", 10) == pytest.approx(95.0)
    cycle = analysis.cycle_from(analysis.successors(model, solution.policy), 0)
    report = analysis.classify_cycle(model, cycle)
    assert report.falls == 0 and report.reward_per_step == pytest.approx(10.0)


def test_results_do_not_depend_on_the_sweep_blocks(kafka, kafka_solution, monkeypatch):
    goto = make(n_pairs=2, zones=3, basis="goto")  # 81 states x 81 joint actions
    noisy = analysis.solve_average_reward(goto, p_fail=0.3)
    monkeypatch.setattr("hexapod_envs.analysis.optimal.SOLVE_CHUNK", 100 * kafka.n_joint_actions)
    blocked = analysis.solve_average_reward(kafka)  # blocks of 100 states, the last of 29
    for name in ("gain", "bias", "policy", "ties"):
        np.testing.assert_allclose(getattr(blocked, name), getattr(kafka_solution, name), atol=1e-9)
    monkeypatch.setattr("hexapod_envs.analysis.optimal.SOLVE_CHUNK", 1)  # a state per block
    single = analysis.solve_average_reward(goto, p_fail=0.3)
    np.testing.assert_allclose(single.gain, noisy.gain, atol=1e-9)
    np.testing.assert_array_equal(single.policy, noisy.policy)


def test_variants_too_large_for_the_exact_solver_are_refused_saying_so():
    model = make(n_pairs=5, zones=4)  # 2 ** 20 states x 2 ** 10 joint actions
    assert not analysis.solvable(model)
    calls = (
        analysis.solve_average_reward,
        lambda m: analysis.best_return(m, 0, 3),
        analysis.expected_reward,
    )
    for call in calls:
        with pytest.raises(ValueError, match="more than the 67108864 the exact solver takes"):
            call(model)
    assert "the largest variant it solves has 5 pairs, 3 zones" in analysis.unsolvable_reason(model)


@pytest.mark.parametrize("p_fail", [-0.1, 1.5, "0.1", True])
def test_bad_p_fail_is_refused(kafka, p_fail):
    with pytest.raises(ValueError, match="p_fail"):
        analysis.solve_average_reward(kafka, p_fail=p_fail)


@pytest.mark.parametrize("s0", ["BCBCB", 729, -1, 2.0, [0, 1, 2]])
def test_bad_start_is_refused(kafka, s0):
    with pytest.raises(ValueError, match="s0"):
        analysis.best_return(kafka, s0, 3)


# -- attractors ------------------------------------------------------------------------------------
HAND_MAP = np.array([1, 2, 0, 0, 3, 6, 5, 7, 5])
"""0 -> 1 -> 2 -> 0 (with 4 -> 3 -> 0), 5 <-> 6 (with 8 -> 5), 7 fixed."""


def test_limit_cycles_of_a_hand_made_map():
    cycle_id, cycles = analysis.limit_cycles(HAND_MAP)
    assert [c.tolist() for c in cycles] == [[0, 1, 2], [5, 6], [7]]
    np.testing.assert_array_equal(cycle_id, [0, 0, 0, 0, 0, 1, 1, 2, 1])
    np.testing.assert_array_equal(analysis.basin_sizes(HAND_MAP), [5, 3, 1])
    assert [c.tolist() for c in analysis.limit_cycles(np.array([2, 0, 1]))[1]] == [[0, 2, 1]]
    assert analysis.cycle_from(HAND_MAP, 4).tolist() == [0, 1, 2]
    assert analysis.cycle_from(np.array([1, 2, 3, 1]), 0).tolist() == [1, 2, 3]


def test_reach_fraction_of_a_hand_made_map():
    assert analysis.reach_fraction(HAND_MAP, [0, 1, 2]) == pytest.approx(5 / 9)
    assert analysis.reach_fraction(HAND_MAP, [2, 0, 1]) == pytest.approx(5 / 9)  # a rotation
    assert analysis.reach_fraction(HAND_MAP, [0, 2, 1]) == 0.0  # the map does not go that way
    assert analysis.reach_fraction(HAND_MAP, [5, 6]) == pytest.approx(3 / 9)
    assert analysis.reach_fraction(HAND_MAP, [3, 0]) == 0.0  # not a cycle


@pytest.mark.parametrize("seed", range(3))
def test_attractors_of_random_maps(seed):
    rng = np.random.default_rng(seed)
    f = rng.integers(0, 500, size=500)
    cycle_id, cycles = analysis.limit_cycles(f)
    sizes = analysis.basin_sizes(f)
    assert sizes.sum() == 500 and np.all(sizes > 0)
    on_cycle = np.concatenate(cycles)
    assert np.unique(on_cycle).size == on_cycle.size
    for k, c in enumerate(cycles):
        assert analysis.is_cycle(f, c) and c[0] == c.min()
        assert analysis.reach_fraction(f, c) == pytest.approx(sizes[k] / 500)
    settled = analysis.settle(f)
    assert np.isin(settled, on_cycle).all()
    np.testing.assert_array_equal(cycle_id[settled], cycle_id)
    path = analysis.trajectory(f, 7, 40)
    expected = [7]
    for _ in range(40):
        expected.append(f[expected[-1]])
    np.testing.assert_array_equal(path, expected)
    starts = np.arange(0, 500, 37)
    for steps in (0, 1, 13, 64):
        expected = [analysis.trajectory(f, s, steps)[-1] for s in starts]
        np.testing.assert_array_equal(analysis.settle(f, steps)[starts], expected)


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda: analysis.limit_cycles(np.array([0, 3])), "next_state"),
        (lambda: analysis.settle(np.array([0.0, 1.0])), "next_state"),
        (lambda: analysis.settle(HAND_MAP, -1), "steps"),
        (lambda: analysis.reach_fraction(HAND_MAP, [0, 0]), "target_states"),
        (lambda: analysis.reach_fraction(HAND_MAP, [9]), "target_states"),
        (lambda: analysis.trajectory(HAND_MAP, 9, 3), "s0"),
    ],
)
def test_attractor_inputs_are_checked(call, match):
    with pytest.raises(ValueError, match=match):
        call()


def random_tables(model: HexapodModel, rng, population: int) -> list[np.ndarray]:
    sizes = model.n_zones**model.obs_sizes
    return [rng.integers(0, model.n_actions, size=(population, n)) for n in sizes]


def test_joint_policy_from_tables_is_what_each_leg_looks_up(cruse):
    rng = np.random.default_rng(2)
    tables = random_tables(cruse, rng, 5)
    policy = analysis.joint_policy_from_tables(cruse, tables)
    assert policy.shape == (5, cruse.n_states)
    zones = cruse.decode_state(np.arange(cruse.n_states))
    for p in range(5):
        actions = np.stack(
            [tables[leg][p][observe(cruse, zones, leg, "index")] for leg in range(cruse.n_legs)],
            axis=1,
        )
        np.testing.assert_array_equal(policy[p], cruse.encode_action(actions))
    single = analysis.joint_policy_from_tables(cruse, [t[3] for t in tables])
    np.testing.assert_array_equal(single, policy[3])


def test_joint_policy_tables_are_checked(cruse):
    rng = np.random.default_rng(3)
    tables = random_tables(cruse, rng, 1)
    with pytest.raises(ValueError, match="leg_tables"):
        analysis.joint_policy_from_tables(cruse, tables[:-1])
    with pytest.raises(ValueError, match=r"leg_tables\[L2\]"):
        analysis.joint_policy_from_tables(cruse, [tables[0], tables[0], *tables[2:]])
    with pytest.raises(ValueError, match=r"leg_tables\[R3\]"):
        analysis.joint_policy_from_tables(cruse, [*tables[:-1], tables[-1] + 2])


def test_successors_without_tables_equal_the_tables(kafka, monkeypatch):
    rng = np.random.default_rng(4)
    policy = rng.integers(0, kafka.n_joint_actions, size=(3, kafka.n_states))
    with_tables = analysis.successors(kafka, policy)
    monkeypatch.setattr("hexapod_envs.model.MAX_TABLE_ENTRIES", 0)
    stepped = make(**PRESETS["Kafka"].kwargs)
    assert not stepped.compilable
    np.testing.assert_array_equal(analysis.successors(stepped, policy), with_tables)


def test_reach_fraction_of_a_population_equals_each_controller(cruse):
    rng = np.random.default_rng(5)
    f = analysis.successors(
        cruse, analysis.joint_policy_from_tables(cruse, random_tables(cruse, rng, 40))
    )
    tripod = analysis.tripod_cycle(cruse)
    f[::2, tripod] = np.roll(tripod, -1)  # half the population walks the tripod once on it
    fractions = analysis.reach_fraction(f, tripod)
    assert fractions.shape == (40,)
    assert np.all(fractions[::2] > 0) and np.all(fractions[1::2] == 0)
    for p in range(40):
        assert analysis.reach_fraction(f[p], tripod) == fractions[p]
        cycle_id, cycles = analysis.limit_cycles(f[p])
        hits = [k for k, c in enumerate(cycles) if set(c) == set(tripod)]
        expected = np.mean(cycle_id == hits[0]) if hits else 0.0
        assert fractions[p] == pytest.approx(expected)


# -- gaits -----------------------------------------------------------------------------------------
def test_tripod_cycles_and_their_classification(kafka, cruse):
    assert names(kafka, analysis.tripod_cycle(kafka)) == ["BCBCBC", "CACACA", "CBCBCB", "ACACAC"]
    six = names(cruse, analysis.tripod_cycle(cruse))
    assert six == ["ADADAD", "BCBCBC", "DCDCDC", "DADADA", "CBCBCB", "CDCDCD"]
    for model, period, speed in ((kafka, 4, 6.0), (cruse, 6, 4.0)):
        report = analysis.classify_cycle(model, analysis.tripod_cycle(model))
        assert report.period == period and report.is_tripod and report.falls == 0
        np.testing.assert_allclose(report.duty_factor, 0.5)
        np.testing.assert_allclose(report.phase_offset, [0, 0.5, 0, 0.5, 0, 0.5])
        assert report.speed == pytest.approx(speed)
    by_leg = analysis.classify_cycle(cruse, analysis.tripod_cycle(cruse)).zones.T
    assert cruse.discretization.format(by_leg[0]) == "ABDDCC"
    assert cruse.discretization.format(by_leg[3]) == "DCCABD"


def test_a_non_tripod_cycle(kafka):
    wave = kafka.encode_state(np.array([[1, 1, 1, 1, 1, 1], [2, 2, 2, 2, 2, 2], [0] * 6]))
    report = analysis.classify_cycle(kafka, wave)  # all six stroke, then all fly: two falls
    assert report.period == 3 and report.falls == 2 and not report.is_tripod
    np.testing.assert_allclose(report.phase_offset, 0.0)
    np.testing.assert_allclose(report.duty_factor, 1 / 3)
    assert report.speed == pytest.approx(4.0)
    assert report.reward_per_step == pytest.approx(4.0 - 2 * kafka.fall_clicks / 3)
    standing = analysis.classify_cycle(kafka, [kafka.encode_state(np.full(6, 1))])
    assert standing.speed == 0 and np.isnan(standing.phase_offset).all()
    np.testing.assert_allclose(standing.duty_factor, 1.0)


def test_impossible_cycles_are_refused(kafka):
    a_to_c = kafka.encode_state(np.array([[0] * 6, [2] * 6]))  # A -> C skips B
    with pytest.raises(ValueError, match="cycle_states"):
        analysis.classify_cycle(kafka, a_to_c)
    with pytest.raises(ValueError, match="zones"):
        analysis.tripod_cycle(make(zones=Discretization("XYZ", (None, "front", "back"))))


# -- symmetry --------------------------------------------------------------------------------------
def tripod_controller(model: HexapodModel, rng) -> list[np.ndarray]:
    """Mirrored shared tables (random elsewhere) that step the robot through the tripod."""
    tripod = model.decode_state(analysis.tripod_cycle(model))
    following = np.roll(tripod, -1, axis=0)
    actions = (following != tripod).astype(np.int64)  # the cyclic basis: advance or stay
    seen = model.observe_index(tripod)
    n = model.morphology.n_pairs
    pairs = [rng.integers(0, 2, size=model.n_zones ** model.obs_sizes[k]) for k in range(n)]
    for k in range(n):
        for leg in (k, k + n):
            pairs[k][seen[:, leg]] = actions[:, leg]
    for k in range(n):  # no observation asks one shared table for two actions
        for leg in (k, k + n):
            assert np.array_equal(pairs[k][seen[:, leg]], actions[:, leg])
    return analysis.mirrored_leg_tables(model, pairs)


def test_symmetric_states_stay_symmetric_and_never_reach_the_tripod(cruse):
    rng = np.random.default_rng(6)
    n = cruse.morphology.n_pairs
    population = [
        analysis.mirrored_leg_tables(
            cruse, [rng.integers(0, 2, size=4 ** cruse.obs_sizes[k]) for k in range(n)]
        )
        for _ in range(30)
    ] + [tripod_controller(cruse, rng) for _ in range(10)]
    tables = [np.stack([c[leg] for c in population]) for leg in range(cruse.n_legs)]
    f = analysis.successors(cruse, analysis.joint_policy_from_tables(cruse, tables))
    symmetric = analysis.symmetric_states(cruse)
    assert np.isin(f[:, symmetric], symmetric).all()
    tripod = analysis.tripod_cycle(cruse)
    settled = analysis.settle(f)[:, symmetric]
    assert not np.isin(settled, tripod).any()
    fractions = analysis.reach_fraction(f, tripod)
    assert np.all(fractions[30:] > 0)
    assert np.all(fractions <= analysis.symmetry_bound(cruse))


def test_mirror_of_states_and_actions(kafka):
    states = np.arange(kafka.n_states)
    np.testing.assert_array_equal(
        analysis.mirror_state(kafka, analysis.mirror_state(kafka, states)), states
    )
    assert names(
        kafka, [analysis.mirror_state(kafka, kafka.encode_state(kafka.parse_init("ABCBCA")))]
    ) == ["BCAABC"]
    actions = np.arange(kafka.n_joint_actions)
    np.testing.assert_array_equal(
        analysis.mirror_action(kafka, analysis.mirror_action(kafka, actions)), actions
    )
    assert analysis.symmetric_states(kafka).size == 27


def test_shared_tables_need_a_symmetric_coupling():
    adjacency = np.eye(6, dtype=bool)
    adjacency[0, 1] = True  # L1 sees L2, R1 does not see R2
    model = make(zones=4, coupling=adjacency)
    pairs = [np.zeros(4 ** model.obs_sizes[k], dtype=np.int64) for k in range(3)]
    with pytest.raises(ValueError, match="coupling"):
        analysis.mirrored_leg_tables(model, pairs)


# -- portrait and demo -----------------------------------------------------------------------------
def test_basin_portrait_writes_a_png(kafka, kafka_solution, tmp_path):
    import matplotlib.image

    f = analysis.successors(kafka, kafka_solution.policy)
    cycle = analysis.tripod_cycle(kafka)
    basin, xy = radial_layout(f, cycle)
    assert basin.size == kafka.n_states and xy.shape == (kafka.n_states, 2)
    np.testing.assert_array_equal(basin[:4], cycle)
    path = analysis.basin_portrait(
        f, cycle, tmp_path / "basin.png", labels=lambda s: names(kafka, s)
    )
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    image = matplotlib.image.imread(path)
    assert image.ndim == 3 and image.shape[0] > 100 and image.std() > 0
    assert [p.name for p in tmp_path.iterdir()] == ["basin.png"]
    with pytest.raises(ValueError, match="cycle"):
        analysis.basin_portrait(f, cycle[::-1], tmp_path / "bad.png")


def test_the_demo_prints_the_reference_figures(capsys):
    main()
    out = capsys.readouterr().out
    for figure in ("optimal 6.000", "optimal 4.000", "60.0", "98.4375%", "ABDDCCABDDCCA"):
        assert figure in out
    tripod, pointer = [line for line in out.splitlines() if line][-2:]  # a pointer under it
    assert tripod.startswith("R3 ") and "`hexapod --help`" in pointer and "README" in pointer
