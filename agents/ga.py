"""The genetic algorithm of the paper's section 3 over cellular-automaton lookup tables.

A genome is a whole CA lookup table: the concatenated tables of the layout (with the paper's
``share="roles"``, one table per leg role, ``4^3 + 4^4 + 4^3 = 384`` genes on Cruse, each a basis
behaviour in ``[0, M)``). A controller's fitness is computed exactly over every joint state, for the
whole population at once, by :mod:`hexapod_envs.analysis`:

- ``fitness="reach"`` (the paper's): the fraction of all joint states whose limit cycle is the
  target gait (the tripod by default). With mirrored legs sharing tables no controller can exceed
  ``4032 / 4096`` on Cruse (the symmetry bound of the README): the paper's 98.4%. A target the robot
  cannot walk (a leg stuck in the tripod's way) is refused.
- ``fitness="speed"``: the mean over all joint states of the long-run reward per step of the limit
  cycle each one runs into (clicks walked, less the fall penalty of every falling step), which is
  defined on every robot, a damaged one included.

On an env whose robots are not the kinematic model's (the MuJoCo body), no exact fitness exists:
each controller is walked on the env's own robots from ``walk_starts`` sampled starts for
``walk_steps`` steps (:class:`agents.walking.Walks`), and its fitness is the fraction of walks that
end on the target gait (reach) or its mean reward per step (speed).
"""

from __future__ import annotations

import difflib
import functools
import json
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from agents.base import Budget
from agents.callbacks import Callback, ProgressBarCallback
from agents.controller import (
    LookupTableController,
    hexapod_model,
    target_cycle,
    write_atomically,
)
from agents.layout import TableLayout
from agents.training import callback_of
from agents.walking import Walks
from hexapod_envs import analysis
from hexapod_envs import validation as check
from hexapod_envs.backend import KINEMATIC
from hexapod_envs.files import NpzEntries, load_npz

FITNESSES = ("reach", "speed")
SELECTIONS = ("tournament", "truncation")
CROSSOVERS = ("uniform", "one_point", "per_table")
FORMAT = "hexapod-gaits/genetic-algorithm"
FORMAT_VERSION = 1
_GA_ENV = "env (the GA scores controllers on a hexapod model)"


@dataclass(frozen=True)
class GAOptions:
    """Hold the GA's options, validated on construction (a ValueError naming a bad one)."""

    fitness: str = "reach"
    """``"reach"``: the fraction of all joint states whose limit cycle is the target gait (the
    paper's); ``"speed"``: the mean over all joint states of their limit cycle's reward per step
    (clicks, falls penalised). See the module docstring."""
    population_size: int = 100
    """Controllers per generation."""
    selection: str = "tournament"
    """``"tournament"`` (the fittest of ``tournament_size`` drawn uniformly, with replacement) or
    ``"truncation"`` (parents drawn uniformly from the best ``truncation_fraction``)."""
    tournament_size: int = 3
    """Controllers drawn per tournament (``selection="tournament"``)."""
    truncation_fraction: float = 0.5
    """The best fraction of the population parents are drawn from (``selection="truncation"``)."""
    crossover: str = "uniform"
    """``"uniform"`` (each gene from either parent), ``"one_point"`` (a prefix of the genome from
    one parent, the rest from the other) or ``"per_table"`` (each role table whole from either)."""
    crossover_rate: float = 0.9
    """Probability that a child is a crossover of its two parents (else a copy of the first)."""
    mutation_rate: float = 0.005
    """Probability per gene that a child's gene is replaced by a different basis behaviour."""
    elitism: int = 2
    """The best controllers copied unchanged into the next generation (best fitness never drops)."""
    shaping: bool = True
    """With the exact reach fitness (the kinematic model's; a walked fitness ignores it), rank
    controllers of equal fitness by two tie-breaks: how many legs make their step of the target
    cycle (over the cycle's states), then the fraction of starts that end on a target state.

    Fitness is 0 for a controller that misses even one step of one leg on the target cycle, which
    is almost every random controller (all 18 table entries the tripod visits must be right, one
    chance in 2^18 with M = 2): without shaping, selection is blind until mutation happens to
    complete the cycle. The tie-breaks never reorder controllers of different fitness."""
    generations: int = 200
    """Generations per :meth:`GeneticAlgorithm.learn` unless it is given ``generations``."""
    walk_starts: int = 16
    """Starts sampled (once) for a fitness measured by walking (a physics env's)."""
    walk_steps: int = 20
    """Decision steps walked from each start for a fitness measured by walking: a generation
    costs ``population_size * walk_starts * walk_steps`` robot steps."""
    seed: int | None = None

    def __post_init__(self) -> None:
        check.choice("fitness", self.fitness, FITNESSES)
        check.integer("population_size", self.population_size, 2)
        check.choice("selection", self.selection, SELECTIONS)
        check.integer("tournament_size", self.tournament_size, 1)
        check.number("truncation_fraction", self.truncation_fraction, 0.0, 1.0, low_open=True)
        check.choice("crossover", self.crossover, CROSSOVERS)
        check.number("crossover_rate", self.crossover_rate, 0.0, 1.0)
        check.number("mutation_rate", self.mutation_rate, 0.0, 1.0)
        check.integer("elitism", self.elitism, 0)
        if self.elitism >= self.population_size:
            raise ValueError(
                f"elitism: expected fewer elites than population_size={self.population_size}, "
                f"got {self.elitism!r}"
            )
        check.flag("shaping", self.shaping)
        check.integer("generations", self.generations, 0)
        check.integer("walk_starts", self.walk_starts, 1)
        check.integer("walk_steps", self.walk_steps, 1)
        check.seed("seed", self.seed)


class GenerationCallback(Callback):
    """Hear of every generation of :meth:`GeneticAlgorithm.learn` too (a callback)."""

    def on_generation(self) -> bool:
        """Act after each generation (``self.learner.history[-1]`` describes it); return False
        to stop the run."""
        return True


class GenerationProgressBar(ProgressBarCallback, GenerationCallback):
    """Show a tqdm progress bar over the generations of a GA run."""

    def on_generation(self) -> bool:
        self.bar.update(1)
        return True


class GeneticAlgorithm:
    """Evolve CA lookup tables on a hexapod env towards a target gait.

    The GA scores whole controllers (exactly over every joint state on the kinematic model, by
    walks from sampled starts on a physics env's robots), so it does not learn from single
    transitions and has no ``update``; otherwise it offers the learners' surface: ``learn``,
    ``act``, ``greedy_controller``, ``save`` / ``load`` and a fitness ``history``.

    Args:
        env: a hexapod PettingZoo env (its ``model`` gives the dynamics the fitness is computed on).
        share: how agents share tables (:meth:`TableLayout.from_env`); ``"roles"`` is the paper's.
        target: the gait the reach fitness aims at: ``"tripod"`` (its default), zone strings or
            joint states of an ordered cycle (see :func:`agents.controller.target_cycle`); a
            ValueError when the robot cannot walk it. The speed fitness takes no target.
        **options: the fields of :class:`GAOptions`.

    Raises:
        TypeError: an unknown option (naming the closest known one).
        ValueError: a bad option, share or target, or an env that is not a hexapod env.

    Attributes:
        population: ``[population_size, n_genes]`` int genomes of the current generation.
        scores: ``[population_size]`` their fitness.
        order: the population's indices, best first (by fitness, then the shaping tie-break).
        history: one dict per generation evaluated (``generation``, ``best``, ``mean``,
            ``seconds`` since the first), generation 0 being the random initial population.
    """

    name = "ga"

    def __init__(self, env, share="roles", target=None, **options) -> None:
        self._build(env, share, target, options)
        shape = (self.options.population_size, self.n_genes)
        self.population = self.rng.integers(0, self.gene_high, size=shape)
        self._score()
        self.generation = 0
        self.budget = Budget("generations", self.options.generations)
        self.history: list[dict] = []
        self._record(0.0)

    def _build(self, env, share, target, options: dict) -> None:
        """Build everything but the population: options, layout, model, fitness, genome and
        generator."""
        known = list(GAOptions.__dataclass_fields__)
        unknown = sorted(set(options) - set(known))
        if unknown:
            close = {name: difflib.get_close_matches(name, known, n=1) for name in unknown}
            hints = "".join(f" (did you mean {c[0]!r} for {n!r}?)" for n, c in close.items() if c)
            raise TypeError(f"unknown option(s) {unknown}{hints}; the options are {known}")
        self.options = GAOptions(**options)
        hexapod_model(env, _GA_ENV)
        self.layout = TableLayout.from_env(env, share)
        self.model = self._model_of(env)
        self.walks = self._walks(env)
        self._scored_on = env  # the env whose robots measure the population's scores
        self.target = self._target(target)
        rows = [self.layout.table_shape(key)[0] for key in self.layout.tables]
        actions = [self.layout.table_shape(key)[1] for key in self.layout.tables]
        self.table_of_gene = np.repeat(np.arange(len(rows)), rows)
        self.gene_high = np.repeat(actions, rows)
        ends = np.cumsum(rows)
        self.table_slices = {
            key: slice(int(end - n), int(end))
            for key, n, end in zip(self.layout.tables, rows, ends, strict=True)
        }
        self.rng = np.random.default_rng(self.options.seed)

    @property
    def n_genes(self) -> int:
        """Return the length of a genome (one gene per row of every table)."""
        return int(self.gene_high.size)

    def _model_of(self, env):
        """Return the env's hexapod model, checked against the layout."""
        model = hexapod_model(env, _GA_ENV)
        if tuple(env.possible_agents) != self.layout.agents:
            raise ValueError(
                f"env: the GA evolves controllers for agents {self.layout.agents}, "
                f"the env has {tuple(env.possible_agents)}"
            )
        tables = {key: np.zeros(self.layout.table_shape(key)[0], int) for key in self.layout.tables}
        LookupTableController(self.layout, tables).check_model(model)
        return model

    def _walks(self, env) -> Walks | None:
        """Return the walks that measure fitness on ``env``'s robots where they are not the
        kinematic model's (None: the fitness is exact)."""
        if getattr(env, "backend", KINEMATIC) is KINEMATIC:
            return None
        opts = self.options
        return Walks(env, opts.walk_starts, opts.walk_steps, opts.seed)

    def _target(self, target) -> np.ndarray | None:
        """Return the reach fitness's target cycle on the current model (None for the speed
        fitness)."""
        if self.options.fitness == "speed":
            if target is not None:
                raise ValueError(
                    f"target: the speed fitness has no target gait, got {target!r} (the reach "
                    "fitness takes one)"
                )
            return None
        cycle = target_cycle(self.model, "tripod" if target is None else target)
        zones = self.model.decode_state(cycle)
        try:
            self.model.basis_actions(zones, np.roll(zones, -1, axis=0), option="target")
        except ValueError as error:
            faults = self.model.config.faults
            robot = f"this robot (faults {faults})" if faults else "this robot"
            raise ValueError(
                f"{error}: {robot} cannot walk the target gait, so the reach fitness would score "
                "every controller 0; give a gait it can walk, or use fitness='speed'"
            ) from None
        return cycle

    @property
    def fitness_label(self) -> str:
        """Return what the fitness measures, in words (for plots and reports)."""
        if self.walks is not None:
            sample = f"{self.walks.n_starts} sampled starts, {self.walks.steps} steps each, walked"
            if self.options.fitness == "speed":
                return f"clicks per step, falls penalised ({sample})"
            return f"fraction of walks ending on the target gait ({sample})"
        if self.options.fitness == "speed":
            return "long-run clicks per step, falls penalised (mean over all starts)"
        return "fraction of all starts reaching the target gait"

    # -- fitness ----------------------------------------------------------------------------------
    def leg_tables(self, genomes: np.ndarray) -> list[np.ndarray]:
        """Return per leg, in agent order, its table ``[..., n_observations]`` out of
        ``genomes [..., n_genes]``."""
        return [genomes[..., self.table_slices[self.layout.groups[a]]] for a in self.layout.agents]

    def policies(self, genomes: np.ndarray) -> np.ndarray:
        """Return ``[..., S]`` the joint policy of each genome of ``genomes [..., n_genes]``."""
        return analysis.joint_policy_from_tables(self.model, self.leg_tables(np.asarray(genomes)))

    def successors(self, genomes: np.ndarray) -> np.ndarray:
        """Return ``[..., S]`` the joint-state map (each state's successor) of each genome."""
        return analysis.successors(self.model, self.policies(genomes))

    def fitness(self, genomes: np.ndarray) -> np.ndarray:
        """Return ``[...]`` the fitness (the option's) of genomes ``[..., n_genes]``, in one
        vectorised call for a whole population."""
        if self.walks is not None:
            return self._walked(self.policies(np.atleast_2d(genomes))).reshape(
                np.shape(genomes)[:-1]
            )
        if self.options.fitness == "speed":
            return self._speed(self.policies(genomes))
        return analysis.reach_fraction(self.successors(genomes), self.target)

    def _walked(self, policies: np.ndarray) -> np.ndarray:
        speed, ends = self.walks.walk(policies)
        if self.options.fitness == "speed":
            return speed
        return np.isin(ends, self.target).mean(axis=-1)

    def _speed(self, policies: np.ndarray) -> np.ndarray:
        next_state, clicks, fallen = analysis.policy_step(self.model, policies)
        reward = clicks - self.model.fall_clicks * fallen
        return analysis.cycle_means(next_state, reward).mean(axis=-1)

    def _score(self) -> None:
        """Score the population and rank it, best first."""
        if self.walks is not None:
            self.scores = self._walked(self.policies(self.population))
            keys = [self.scores]
        elif self.options.fitness == "speed":
            self.scores = self._speed(self.policies(self.population))
            keys = [self.scores]
        else:
            next_state = self.successors(self.population)
            on_target = np.zeros(self.model.n_states, dtype=bool)
            on_target[self.target] = True
            landing = on_target[analysis.settle(next_state)].mean(axis=-1)
            # analysis.reach_fraction, from the settled states computed once for both keys
            self.scores = np.where(analysis.is_cycle(next_state, self.target), landing, 0.0)
            keys = [self.scores]
            if self.options.shaping:
                decode = self.model.decode_state
                made = decode(next_state[..., self.target]) == decode(np.roll(self.target, -1))
                keys = [landing, made.sum(axis=(-2, -1)), self.scores]
        self.order = np.lexsort([-key for key in keys])  # the last key is the primary one
        self.rank = np.empty_like(self.order)
        self.rank[self.order] = np.arange(self.order.size)

    # -- one generation ---------------------------------------------------------------------------
    def _select(self, n: int) -> np.ndarray:
        """Return the indices of ``n`` parents, drawn by the option's selection."""
        opts, size = self.options, self.order.size
        if opts.selection == "tournament":
            drawn = self.rng.integers(0, size, size=(n, opts.tournament_size))
            return drawn[np.arange(n), np.argmin(self.rank[drawn], axis=1)]
        pool = self.order[: max(1, round(opts.truncation_fraction * size))]
        return pool[self.rng.integers(0, pool.size, size=n)]

    def _crossover_mask(self, n: int) -> np.ndarray:
        """Return ``[n, n_genes]`` bool, where the child takes the gene from its first parent."""
        opts, rng = self.options, self.rng
        if opts.crossover == "uniform":
            mask = rng.random((n, self.n_genes)) < 0.5
        elif opts.crossover == "one_point":
            cut = rng.integers(1, max(self.n_genes, 2), size=n)
            mask = np.arange(self.n_genes) < cut[:, None]
        else:
            mask = (rng.random((n, len(self.table_slices))) < 0.5)[:, self.table_of_gene]
        crossed = rng.random(n) < opts.crossover_rate
        return mask | ~crossed[:, None]

    def _mutate(self, children: np.ndarray) -> np.ndarray:
        """Replace each gene with probability ``mutation_rate`` by a different value."""
        high = self.gene_high
        hit = self.rng.random(children.shape) < self.options.mutation_rate
        shift = 1 + (self.rng.random(children.shape) * (high - 1)).astype(np.int64)
        return np.where(hit, (children + shift) % high, children)

    def step(self) -> None:
        """Breed the next generation (elites, then children of selected parents) and score it."""
        opts = self.options
        n = opts.population_size - opts.elitism
        elites = self.population[self.order[: opts.elitism]]
        first, second = self.population[self._select(n)], self.population[self._select(n)]
        children = self._mutate(np.where(self._crossover_mask(n), first, second))
        self.population = np.concatenate([elites, children])
        self._score()
        self.generation += 1

    def _record(self, seconds: float) -> None:
        self.history.append(
            {
                "generation": self.generation,
                "best": float(self.scores.max()),
                "mean": float(self.scores.mean()),
                "seconds": seconds,
            }
        )

    # -- the learner surface ----------------------------------------------------------------------
    def learn(
        self,
        env,
        generations: int | None = None,
        callbacks: Callback | list[Callback] | None = None,
        progress_bar: bool = False,
    ) -> GeneticAlgorithm:
        """Run ``generations`` generations (the option by default) on ``env``'s model.

        On an env other than the one it was scored on, the current population is rescored on
        ``env``'s robots first, so that a run can go on with another variant of the same robot (a
        fault, say).

        Args:
            env: a hexapod env with the agents the GA was made for.
            generations: how many generations to breed (integer >= 0); None: the option's.
            callbacks: they get ``init_callback``, ``on_training_start`` and
                ``on_training_end``; a :class:`GenerationCallback` also ``on_generation`` after
                each generation, and stops the run by returning False.
            progress_bar: a progress bar over the generations.

        Returns:
            The GA itself.

        Raises:
            ValueError: a bad ``generations``, or an env the GA's controllers do not fit.
        """
        generations = self.options.generations if generations is None else generations
        check.integer("generations", generations, 0)
        callback = callback_of(callbacks, progress_bar, GenerationProgressBar)
        per_generation = [c for c in callback.callbacks if isinstance(c, GenerationCallback)]
        if env is not self._scored_on:
            self.model = self._model_of(env)
            self.walks = self._walks(env)
            self._scored_on = env
            if self.target is not None:
                self.target = self._target(self.target)
            self._score()
        self.budget = Budget("generations", generations)
        callback.init_callback(self)
        callback.on_training_start()
        start = time.perf_counter() - self.history[-1]["seconds"]
        for done in range(1, generations + 1):
            self.step()
            self._record(time.perf_counter() - start)
            self.budget = Budget("generations", generations, done)
            if not all([c.on_generation() for c in per_generation]):
                break
        callback.on_training_end()
        return self

    @property
    def best_genome(self) -> np.ndarray:
        """Return a copy of the best genome of the current generation."""
        return self.population[self.order[0]].copy()

    @property
    def best_fitness(self) -> float:
        """Return the best fitness of the current generation."""
        return float(self.scores.max())

    def greedy_controller(self) -> LookupTableController:
        """Return the best controller of the current generation."""
        genome = self.best_genome
        tables = {key: genome[sl] for key, sl in self.table_slices.items()}
        return LookupTableController(self.layout, tables)

    def act(self, observations: dict, explore: bool = False) -> dict:
        """Return the best controller's actions for the agents in ``observations``.

        The GA explores through its population, not through actions: ``explore`` is accepted for
        the learners' common surface and changes nothing.
        """
        return self.greedy_controller().act(observations)

    # -- persistence ------------------------------------------------------------------------------
    def save(self, path: str | Path) -> None:
        """Write the GA's whole state (npz, no pickle, atomically); :meth:`load` resumes it."""
        meta = {
            "format": FORMAT,
            "version": FORMAT_VERSION,
            "options": asdict(self.options),
            "groups": self.layout.groups,
            "agents": list(self.layout.agents),
            "target": None if self.target is None else self.target.tolist(),
            "generation": self.generation,
            "history": self.history,
            "rng": self.rng.bit_generator.state,
        }
        arrays = {"meta": np.array(json.dumps(meta)), "population": self.population}
        write_atomically(path, lambda file: np.savez(file, **arrays))

    @classmethod
    def load(cls, path: str | Path, env) -> GeneticAlgorithm:
        """Read a GA saved by :meth:`save`, for ``env``; learning continues where it stopped.

        Raises:
            ValueError: whatever is wrong with the file, naming it.
        """
        build = functools.partial(cls._from_saved, env=env)
        return load_npz(path, "meta", "a genetic algorithm file", (FORMAT, FORMAT_VERSION), build)

    @classmethod
    def _from_saved(cls, meta: dict, entries: NpzEntries, env) -> GeneticAlgorithm:
        options = check.mapping("options", meta["options"])
        ga = cls.__new__(cls)
        ga._build(env, meta["groups"], meta["target"], options)
        shape = (ga.options.population_size, ga.n_genes)
        population = entries.read("population", shape, "iu")
        if np.any((population < 0) | (population >= ga.gene_high)):
            raise ValueError(
                f"expected a population of {shape} genes within the env's action "
                f"spaces, got {population.dtype} of shape {population.shape}"
            )
        history = meta["history"]
        if not isinstance(history, list) or not all(isinstance(h, dict) for h in history):
            raise ValueError(f"history: expected a list of generation records, got {history!r:.80}")
        ga.population = population.astype(np.int64)
        ga._score()
        ga.generation = check.integer("generation", meta["generation"], 0)
        ga.budget = Budget("generations", ga.options.generations)
        ga.history = history
        check.restore_state(ga.rng, meta["rng"])
        return ga
