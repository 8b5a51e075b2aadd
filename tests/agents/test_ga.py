"""The genetic algorithm over CA lookup tables (the paper's section 3)."""

from __future__ import annotations

import json
import zipfile

import numpy as np
import pytest
from matrix_games import CLIMBING, MatrixGameEnv
from memory import peak_memory
from npy_files import npy_claiming, npz_with

from agents.controller import LookupTableController, tripod_controller
from agents.ga import GenerationCallback, GeneticAlgorithm
from agents.registry import LEARNERS
from hexapod_envs import cruse_v0, kafka_v0
from hexapod_envs.analysis import gaits, solve_average_reward, symmetry

BOUND = 4032 / 4096


@pytest.fixture(scope="module")
def cruse():
    return cruse_v0.parallel_env()


def genome_of(ga: GeneticAlgorithm, controller: LookupTableController) -> np.ndarray:
    return np.concatenate([controller.tables[key] for key in ga.table_slices])


def reach_by_iteration(next_state: np.ndarray, cycle: np.ndarray) -> float:
    """The reach fraction the slow way: walk every start S steps, then check the cycle."""
    state = np.arange(next_state.size)
    for _ in range(next_state.size):
        state = next_state[state]
    if not np.array_equal(next_state[cycle], np.roll(cycle, -1)):
        return 0.0
    return float(np.isin(state, cycle).mean())


class StopAt(GenerationCallback):
    def __init__(self, fitness: float) -> None:
        self.fitness = fitness
        self.generations = 0

    def on_generation(self) -> bool:
        self.generations += 1
        return self.learner.best_fitness < self.fitness


def test_genome_layout_is_the_papers_384_role_genes(cruse):
    ga = GeneticAlgorithm(cruse, seed=0, population_size=4)
    assert ga.n_genes == 4**3 + 4**4 + 4**3 == 384
    assert {k: s.stop - s.start for k, s in ga.table_slices.items()} == {
        "front": 64,
        "centre": 256,
        "rear": 64,
    }
    assert ga.population.shape == (4, 384)
    assert ga.population.min() >= 0 and ga.population.max() < 2


def test_fitness_equals_a_per_controller_computation(cruse):
    ga = GeneticAlgorithm(cruse, seed=0, population_size=4)
    rng = np.random.default_rng(1)
    hand = genome_of(ga, tripod_controller(cruse))
    flips = rng.random((24, ga.n_genes)) < rng.uniform(0, 0.04, (24, 1))
    genomes = np.concatenate([hand[None], np.where(flips, 1 - hand, hand), ga.population])
    fitness = ga.fitness(genomes)
    assert len(np.unique(fitness)) > 5  # varied, not all zero
    cycle = gaits.tripod_cycle(cruse.model)
    for genome, value in zip(genomes, fitness, strict=True):
        tables = {key: genome[sl] for key, sl in ga.table_slices.items()}
        controller = LookupTableController(ga.layout, tables)
        assert controller.reach_fraction(cruse.model) == value
        assert reach_by_iteration(controller.successors(cruse.model), cycle) == value
    assert fitness[0] == 3100 / 4096


def test_ga_reaches_the_symmetry_bound_on_cruse(cruse):
    ga = GeneticAlgorithm(cruse, seed=0, population_size=100)
    stop = StopAt(BOUND)
    ga.learn(cruse, generations=300, callbacks=[stop])
    assert ga.best_fitness == BOUND == symmetry.symmetry_bound(cruse.model)
    assert stop.generations == ga.generation < 300  # the callback stopped the run
    assert ga.scores.max() <= BOUND
    best = ga.greedy_controller()
    assert best.reach_fraction(cruse.model) == BOUND
    # the only starts that miss the tripod are the 64 mirror-symmetric ones
    cycle_id, cycles = best.attractors(cruse.model)
    tripod = set(gaits.tripod_cycle(cruse.model).tolist())
    (index,) = [i for i, c in enumerate(cycles) if set(c.tolist()) == tripod]
    missed = np.flatnonzero(cycle_id != index)
    np.testing.assert_array_equal(missed, symmetry.symmetric_states(cruse.model))


def test_best_fitness_never_drops_with_elitism(cruse):
    ga = GeneticAlgorithm(cruse, seed=3, population_size=30, elitism=1, mutation_rate=0.02)
    ga.learn(cruse, generations=25)
    best = np.array([h["best"] for h in ga.history])
    assert best.size == 26 and best[-1] > 0
    assert np.all(np.diff(best) >= 0)
    assert [h["generation"] for h in ga.history] == list(range(26))


def test_a_seed_determines_the_run(cruse):
    runs = [GeneticAlgorithm(cruse, seed=11, population_size=20).learn(cruse, 8) for _ in range(2)]
    np.testing.assert_array_equal(runs[0].population, runs[1].population)
    assert [h["best"] for h in runs[0].history] == [h["best"] for h in runs[1].history]
    other = GeneticAlgorithm(cruse, seed=12, population_size=20).learn(cruse, 8)
    assert not np.array_equal(other.population, runs[0].population)


@pytest.mark.parametrize("selection", ["tournament", "truncation"])
@pytest.mark.parametrize("crossover", ["uniform", "one_point", "per_table"])
def test_every_operator_keeps_the_elites_and_valid_genes(cruse, selection, crossover):
    ga = GeneticAlgorithm(
        cruse, seed=5, population_size=12, elitism=3, selection=selection, crossover=crossover
    )
    for _ in range(3):
        elites = ga.population[ga.order[:3]].copy()
        ga.step()
        np.testing.assert_array_equal(ga.population[:3], elites)
        assert ga.population.min() >= 0 and ga.population.max() < 2


def test_crossover_masks_have_their_shape(cruse):
    ga = GeneticAlgorithm(cruse, seed=0, population_size=4, crossover="per_table", crossover_rate=1)
    mask = ga._crossover_mask(200)
    for sl in ga.table_slices.values():
        assert np.all(mask[:, sl] == mask[:, sl][:, :1])  # a whole table from one parent
    assert 0 < mask.mean() < 1
    ga = GeneticAlgorithm(cruse, seed=0, population_size=4, crossover="one_point", crossover_rate=1)
    mask = ga._crossover_mask(200)
    assert np.all(np.diff(mask.astype(int), axis=1) <= 0)  # a prefix from the first parent
    assert mask[:, 0].all() and not mask[:, -1].any()
    ga = GeneticAlgorithm(cruse, seed=0, population_size=4, crossover_rate=0)
    assert ga._crossover_mask(50).all()  # no crossover: copies of the first parent


def test_mutation_changes_exactly_the_hit_genes(cruse):
    ga = GeneticAlgorithm(cruse, seed=0, population_size=4, mutation_rate=1)
    assert np.all(ga._mutate(ga.population) != ga.population)
    ga = GeneticAlgorithm(cruse, seed=0, population_size=4, mutation_rate=0)
    np.testing.assert_array_equal(ga._mutate(ga.population), ga.population)


def test_any_ordered_cycle_can_be_the_target(cruse):
    tripod = gaits.tripod_cycle(cruse.model)
    strings = [cruse.model.discretization.format(z) for z in cruse.model.decode_state(tripod)]
    rotated = GeneticAlgorithm(cruse, seed=2, population_size=10, target=strings[2:] + strings[:2])
    default = GeneticAlgorithm(cruse, seed=2, population_size=10)
    hand = genome_of(default, tripod_controller(cruse))
    assert rotated.fitness(hand) == default.fitness(hand) == 3100 / 4096
    with pytest.raises(ValueError, match="cannot walk the target gait"):
        GeneticAlgorithm(cruse, seed=2, population_size=10, target=strings[::-1])  # backwards


def test_save_load_resumes_the_run_exactly(cruse, tmp_path):
    whole = GeneticAlgorithm(cruse, seed=4, population_size=16).learn(cruse, 6)
    half = GeneticAlgorithm(cruse, seed=4, population_size=16).learn(cruse, 3)
    path = tmp_path / "ga.npz"
    half.save(path)
    loaded = GeneticAlgorithm.load(path, cruse)
    np.testing.assert_array_equal(loaded.population, half.population)
    np.testing.assert_array_equal(loaded.scores, half.scores)
    assert loaded.options == half.options and loaded.generation == 3
    loaded.learn(cruse, 3)
    np.testing.assert_array_equal(loaded.population, whole.population)
    assert [h["best"] for h in loaded.history] == [h["best"] for h in whole.history]
    np.savez(tmp_path / "other.npz", population=whole.population)
    with pytest.raises(ValueError, match="not a genetic algorithm"):
        GeneticAlgorithm.load(tmp_path / "other.npz", cruse)


def test_the_learner_surface(cruse):
    assert LEARNERS["ga"] is GeneticAlgorithm
    ga = GeneticAlgorithm(cruse, seed=1, population_size=10).learn(cruse, 2, progress_bar=True)
    controller = ga.greedy_controller()
    assert controller.reach_fraction(cruse.model) == ga.best_fitness
    observations, _ = cruse.reset(seed=0)
    while cruse.agents:
        actions = ga.act(observations)
        assert actions == controller.act(observations)
        observations, *_ = cruse.step(actions)
    assert not hasattr(ga, "update")


def test_ga_on_kafka_evolves_full_coupling_tables():
    env = kafka_v0.parallel_env()
    ga = GeneticAlgorithm(env, seed=0, population_size=8).learn(env, 2)
    assert ga.n_genes == 3 * 3**6
    assert ga.scores.shape == (8,)


@pytest.mark.parametrize(
    ("option", "value"),
    [
        ("population_size", 1),
        ("population_size", 2.5),
        ("selection", "roulette"),
        ("tournament_size", 0),
        ("truncation_fraction", 0),
        ("truncation_fraction", 1.5),
        ("crossover", "two_point"),
        ("crossover_rate", -0.1),
        ("crossover_rate", float("nan")),
        ("mutation_rate", 2),
        ("elitism", -1),
        ("elitism", 10),
        ("shaping", 1),
        ("fitness", "distance"),
        ("generations", -1),
        ("generations", True),
        ("seed", -3),
        ("seed", "a"),
    ],
)
def test_every_bad_option_is_refused(cruse, option, value):
    with pytest.raises(ValueError, match=option):
        GeneticAlgorithm(cruse, **{"population_size": 10, option: value})


def test_bad_arguments_are_refused(cruse):
    with pytest.raises(TypeError, match="unknown option"):
        GeneticAlgorithm(cruse, mutation=0.1)
    with pytest.raises(ValueError, match="target"):
        GeneticAlgorithm(cruse, target="wave")
    with pytest.raises(ValueError, match="hexapod"):
        GeneticAlgorithm(MatrixGameEnv(CLIMBING))
    ga = GeneticAlgorithm(cruse, population_size=4)
    with pytest.raises(ValueError, match="generations"):
        ga.learn(cruse, generations=-2)
    with pytest.raises(ValueError, match="progress_bar"):
        ga.learn(cruse, 1, progress_bar="yes")
    with pytest.raises(ValueError, match="callbacks"):
        ga.learn(cruse, 1, callbacks=[print])
    with pytest.raises(ValueError, match="model"):
        ga.learn(kafka_v0.parallel_env())


# -- the speed fitness ----------------------------------------------------------------------------
def test_speed_fitness_is_the_mean_limit_cycle_reward_over_every_start(cruse):
    ga = GeneticAlgorithm(cruse, seed=0, population_size=6, fitness="speed")
    hand = genome_of(ga, tripod_controller(cruse))
    genomes = np.concatenate([hand[None], ga.population])
    fitness = ga.fitness(genomes)
    for genome, value in zip(genomes, fitness, strict=True):
        controller = LookupTableController(
            ga.layout, {key: genome[sl] for key, sl in ga.table_slices.items()}
        )
        cycle_id, cycles = controller.attractors(cruse.model)
        rewards = [gaits.classify_cycle(cruse.model, c).reward_per_step for c in cycles]
        assert value == pytest.approx(np.mean(np.array(rewards)[cycle_id]), abs=1e-12)
    # 3100 starts reach the tripod's 4 clicks/step; no cycle earns less than a fall per step
    assert (3100 * 4.0 - 996 * 12.0) / 4096 <= fitness[0] <= 4.0
    np.testing.assert_array_equal(ga.scores, ga.fitness(ga.population))
    assert ga.fitness_label.startswith("long-run clicks per step")


def test_a_stuck_leg_refuses_the_tripod_and_the_speed_fitness_learns_to_walk():
    env = kafka_v0.parallel_env(faults={"L2": "stuck"})
    with pytest.raises(ValueError, match=r"cannot walk the target gait.*fitness='speed'"):
        GeneticAlgorithm(env, seed=0)
    with pytest.raises(ValueError, match="target"):
        GeneticAlgorithm(env, seed=0, fitness="speed", target="tripod")
    ga = GeneticAlgorithm(env, seed=0, fitness="speed", population_size=30).learn(env, 15)
    best = [h["best"] for h in ga.history]
    assert np.all(np.diff(best) >= 0) and best[-1] > best[0] > -12
    optimum = solve_average_reward(env.model).gain.mean()
    assert best[-1] <= optimum + 1e-9  # no controller beats the DP optimum


def test_a_speed_run_resumes_from_its_file(tmp_path):
    env = kafka_v0.parallel_env(faults={"L1": "stuck"})
    whole = GeneticAlgorithm(env, seed=5, population_size=10, fitness="speed").learn(env, 4)
    half = GeneticAlgorithm(env, seed=5, population_size=10, fitness="speed").learn(env, 2)
    half.save(tmp_path / "ga.npz")
    loaded = GeneticAlgorithm.load(tmp_path / "ga.npz", env).learn(env, 2)
    np.testing.assert_array_equal(loaded.population, whole.population)
    assert loaded.target is None and loaded.options.fitness == "speed"


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (lambda meta, arrays: arrays.update(population=np.zeros((3, 3))), "population"),
        (lambda meta, arrays: meta.update(generation="a"), "generation: expected an integer"),
        (lambda meta, arrays: meta.update(history=5), "history: expected a list"),
        (lambda meta, arrays: meta.update(options=[1]), "options: expected a table"),
        (lambda meta, arrays: meta["options"].update(popsize=3), "popsize"),
        (lambda meta, arrays: meta.update(rng={"bit_generator": "PCG64", "state": 1}), "rng"),
        (lambda meta, arrays: meta.pop("groups"), "missing 'groups'"),
        (lambda meta, arrays: meta.update(version=7), "not a genetic algorithm file of format"),
    ],
)
def test_every_malformed_ga_file_is_a_value_error_naming_it(cruse, tmp_path, change, message):
    path = tmp_path / "ga.npz"
    GeneticAlgorithm(cruse, population_size=4, elitism=1, seed=0).save(path)
    with np.load(path) as data:
        arrays = {key: data[key] for key in data.files}
    meta = json.loads(arrays.pop("meta").item())
    change(meta, arrays)
    np.savez(path, meta=np.array(json.dumps(meta)), **arrays)
    with pytest.raises(ValueError, match=rf"ga\.npz: .*{message}"):
        GeneticAlgorithm.load(path, cruse)


@pytest.mark.parametrize("content", [b"", b"PK\x03\x04 a torn zip", b"plain text"])
def test_a_file_that_is_no_ga_is_a_value_error_naming_it(cruse, tmp_path, content):
    path = tmp_path / "ga.npz"
    path.write_bytes(content)
    with pytest.raises(ValueError, match=r"ga\.npz: not a genetic algorithm file"):
        GeneticAlgorithm.load(path, cruse)


def test_an_unknown_option_names_the_closest(cruse):
    with pytest.raises(TypeError, match="did you mean 'population_size'"):
        GeneticAlgorithm(cruse, popsize=10)


def test_on_a_physics_env_the_fitness_is_walked_on_the_body():
    """No exact fitness exists for the MuJoCo body: each controller walks sampled starts, the same
    ones at every generation, so the scores repeat; the DP tripod walks the belt from BCBCBC."""
    from agents.walking import Walks
    from hexapod_envs import kafka_physics_v0

    body = kafka_physics_v0.parallel_env()
    options = {"population_size": 3, "elitism": 1, "walk_starts": 2, "walk_steps": 3, "seed": 4}
    first = GeneticAlgorithm(body, fitness="speed", **options).learn(body, generations=1)
    again = GeneticAlgorithm(body, fitness="speed", **options).learn(body, generations=1)
    np.testing.assert_array_equal(first.scores, again.scores)
    assert "walked" in first.fitness_label and first.walks is not None
    np.testing.assert_array_equal(  # the fitness is the walks' own measure
        first.fitness(first.population),
        Walks(body, 2, 3, 4).walk(first.policies(first.population))[0],
    )
    kafka = kafka_v0.parallel_env()
    assert GeneticAlgorithm(kafka, fitness="speed", population_size=2, elitism=0).walks is None
    policy = solve_average_reward(kafka.model).policy
    walks = Walks(body, 1, 12, 0)
    walks.starts[:] = kafka.model.encode_state(kafka.model.parse_init("BCBCBC"))
    speed, _ = walks.walk(policy[None])
    assert speed[0] >= 4.0  # two thirds of the kinematic 6.0, as the body's own tests hold


def test_a_ga_file_declaring_a_huge_population_is_refused_before_it_is_read(cruse, tmp_path):
    path = tmp_path / "ga.npz"
    GeneticAlgorithm(cruse, population_size=4, elitism=1, seed=0).save(path)
    with zipfile.ZipFile(path) as archive:
        meta = archive.read("meta.npy")
    npz_with(path, {"meta": meta, "population": npy_claiming((2**24, 384), np.int64)})  # 48 GiB
    message = r"ga\.npz: .*entry 'population': expected shape"
    with peak_memory() as peak, pytest.raises(ValueError, match=message):
        GeneticAlgorithm.load(path, cruse)
    assert peak.bytes < 2**22
