"""N robots on N treadmills, stepped in place: the kinematic backend of every environment.

It adds to :class:`HexapodModel`'s dynamics what is not a function of (zones, action): the action
failures (``p_fail``), the slip (``slip_std``), the odometers and the reward.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from hexapod_envs.model import HexapodModel

Generators = np.random.Generator | Sequence[np.random.Generator]
"""Where a batch's random numbers come from: one generator for the whole batch, or one per robot
(each robot then draws from its own, in order, exactly what a batch of one draws: the robots of
separate environments, stepped together)."""


def draw_each(
    rng: Generators, n: int, draw: Callable[[np.random.Generator, int], np.ndarray]
) -> np.ndarray:
    """Return ``draw(rng, n)`` (the draws of ``n`` robots), or, given one generator per robot,
    every robot's ``draw(generator, 1)`` in turn, stacked along the first axis.

    Raises:
        ValueError: a sequence of generators that is not ``n`` long.
    """
    if isinstance(rng, np.random.Generator):
        return draw(rng, n)
    if len(rng) != n:
        raise ValueError(
            f"rng: expected a generator or {n} of them (one per robot), got {len(rng)}"
        )
    return np.concatenate([draw(generator, 1) for generator in rng])


class FailureSampler:
    """Draw which legs' actions fail: each leg independently with probability ``p``, as one bit
    mask per robot (leg ``j`` at bit ``n_legs - 1 - j``, its place in a joint action of two-action
    legs).

    Each robot takes one 32-bit half of a raw generator word (Walker's alias method over the
    ``2 ** n_legs`` masks), so a mask's probability is within ``2 ** (n_legs - 33)`` of exact
    (7e-9 for six legs); a batch of ``n`` draws ``ceil(n / 2)`` words, so a batch of one draws one
    word per step, as :meth:`draw_one` does.
    """

    BITS = 32

    def __init__(self, n_legs: int, p: float) -> None:
        masks = np.arange(2**n_legs)
        failures = np.array([bin(m).count("1") for m in masks])
        probs = p**failures * (1.0 - p) ** (n_legs - failures)
        self.shifts = np.arange(n_legs - 1, -1, -1)
        threshold, alias = self._alias_table(probs * len(masks))
        shift = self.BITS - n_legs
        top = 2**self.BITS - 1
        bound = [min((c << shift) + round(t * 2.0**shift), top) for c, t in enumerate(threshold)]
        self._shift, self._bound = shift, bound
        self._pick = np.stack([alias, masks], axis=1).ravel().tolist()  # [2 c + kept]
        self._low_half_first = sys.byteorder == "little"
        # The same tables as arrays, for draw.
        self.column_shift = np.uint32(shift)
        self.bound = np.array(bound, dtype=np.uint32)
        self.pick = np.array(self._pick, dtype=np.int64)

    @staticmethod
    def _alias_table(scaled: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        threshold = scaled.copy()
        alias = np.arange(len(scaled))
        small = [i for i in range(len(scaled)) if scaled[i] < 1.0]
        large = [i for i in range(len(scaled)) if scaled[i] >= 1.0]
        while small and large:
            s, g = small.pop(), large.pop()
            alias[s] = g
            threshold[g] -= 1.0 - threshold[s]
            (small if threshold[g] < 1.0 else large).append(g)
        threshold[small + large] = 1.0
        return threshold, alias

    def draw(self, rng: Generators, n: int) -> np.ndarray:
        """Return ``[n]`` failure masks (see :data:`Generators`: one generator per robot gives each
        robot the mask :meth:`draw_one` draws from it)."""
        if isinstance(rng, np.random.Generator):
            half = rng.bit_generator.random_raw((n + 1) // 2).view(np.uint32)[:n]
        else:
            words = np.fromiter((g.bit_generator.random_raw() for g in rng), np.uint64, n)
            half = (words & 0xFFFFFFFF if self._low_half_first else words >> 32).astype(np.uint32)
        column = (half >> self.column_shift).astype(np.intp)
        return self.pick[2 * column + (half < self.bound[column])]

    def draw_one(self, rng: np.random.Generator) -> int:
        """Return one robot's failure mask: :meth:`draw` of one robot, in Python integers."""
        word = rng.bit_generator.random_raw()
        half = word & 0xFFFFFFFF if self._low_half_first else word >> 32
        column = half >> self._shift
        return self._pick[2 * column + (half < self._bound[column])]

    def bits(self, masks: np.ndarray) -> np.ndarray:
        """Return ``[n, n_legs]`` bool, the legs whose action fails under ``masks [n]``."""
        return ((masks[:, None] >> self.shifts) & 1).astype(bool)


def random_zones(model: HexapodModel, rng: Generators, n: int) -> np.ndarray:
    """Return ``[n, n_legs]`` random starts: each leg's zone uniform, so that joint states are
    uniform (lifted legs then held up; see :data:`Generators`)."""
    drawn = draw_each(rng, n, lambda g, k: g.integers(0, model.n_zones, size=(k, model.n_legs)))
    return model.hold_lifted(drawn)


def observe_states(model: HexapodModel, state: np.ndarray) -> np.ndarray:
    """Return ``[n, n_legs]`` each leg's observation, as one mixed-radix index (self first), of
    the joint states ``state [n]`` (through :attr:`HexapodModel.observation_table` where there is
    one)."""
    table = model.observation_table
    if table is None:
        return model.observe_index(model.decode_state(state))
    return table.take(state, axis=0)


def slip_draws(rng: Generators, n: int) -> np.ndarray:
    """Return ``[n]`` standard normal draws for the slip of ``n`` robots (:data:`Generators`)."""
    return draw_each(rng, n, lambda g, k: g.standard_normal(k))


def odometer_reward(
    model: HexapodModel,
    odometer: np.ndarray,
    clicks: np.ndarray,
    fallen: np.ndarray,
    fall_share: float = 1.0,
) -> tuple[np.ndarray, np.ndarray]:
    """Return the odometers ``[n]`` after walking ``clicks [n]``, and the step's reward.

    Every backend's reward is this: the clicks (with ``odometer="integer"``, the whole clicks the
    odometer passed instead) less ``fall_share * fall_clicks`` on a fall (``fallen [n]``; a step
    shorter than a decision step is charged its share of the penalty).

    Returns:
        ``(odometer, reward)``, two new arrays ``[n]``.
    """
    after = odometer + clicks
    walked = clicks
    if model.config.odometer == "integer":
        walked = np.floor(after) - np.floor(odometer)
    return after, walked - fall_share * model.fall_clicks * fallen


@dataclass
class StepOutcome:
    """Hold what one step of a batch returns, each an array over the robots."""

    reward: np.ndarray  # [N] float64 clicks, fall penalty included
    clicks: np.ndarray  # [N] float64 distance walked this step, in clicks
    fallen: np.ndarray  # [N] bool


class RobotBatch:
    """Step ``n`` robots sharing one model through their joint states: the kinematic backend.

    Attributes (arrays over the robots; :meth:`reset` writes into them, a step may replace them
    by new arrays, so read them from the batch after each call rather than keep them):
    ``state [n]`` joint state indices (mixed radix, ``L1`` most significant), ``odometer [n]``
    clicks walked since the robot's reset (distance only), ``steps [n]`` steps since its reset.

    Randomness comes only from the generators passed to each call (one for the batch, or one per
    robot: :data:`Generators`). A step draws the action failures for every robot, then the slip,
    so a batch of one draws what a single env draws.
    """

    def __init__(self, model: HexapodModel, n: int) -> None:
        self.model = model
        self.n = n
        self.state = np.zeros(n, dtype=np.int64)
        self.odometer = np.zeros(n)
        self.steps = np.zeros(n, dtype=np.int64)
        self.tables = model.tables if model.compilable else None
        p_fail = model.config.p_fail
        self.failures = FailureSampler(model.n_legs, p_fail) if p_fail > 0 else None
        self._init_state = None if model.init is None else int(model.encode_state(model.init))
        # With two actions of which 0 stays in every zone, a failed leg's action is its bit of
        # the joint action cleared.
        self._failing_clears_bits = model.n_actions == 2 and not model.stay_action.any()
        self._scalar = None  # the tables as flat arrays and lists, for step_one
        if self.tables is not None and (self.failures is None or self._failing_clears_bits):
            tables = self.tables
            self._scalar = (
                tables.next_state.ravel(),
                tables.outcome.ravel(),
                tables.outcome_clicks.tolist(),
                tables.outcome_fallen.tolist(),
                model.n_joint_actions,
                model.fall_clicks,
            )

    def draws_random(self, init=None) -> bool:
        """Return whether :meth:`reset` with ``init`` or a step draws random numbers (a random
        start, action failures, slip)."""
        config = self.model.config
        return self.model.start(init) is None or self.failures is not None or config.slip_std > 0

    @property
    def zones(self) -> np.ndarray:
        """Return ``[n, n_legs]`` zone indices (decoded from the joint states: a fresh array)."""
        return self.model.decode_state(self.state)

    def observe_index(self) -> np.ndarray:
        """Return ``[n, n_legs]`` each leg's observation as one mixed-radix index (self first)."""
        return observe_states(self.model, self.state)

    def reset(self, rng: Generators, init=None, mask: np.ndarray | None = None) -> None:
        """Reset the robots in ``mask`` (all by default) to ``init`` (the model's by default).

        Args:
            rng: the generators of a random start (:data:`Generators`: one per robot reset, if a
                sequence).
            init: anything :meth:`HexapodModel.parse_init` takes; ``"random"`` draws each leg's
                zone uniformly, so that joint states are uniform.
            mask: ``[n]`` bool, the robots to reset; None: all.
        """
        model = self.model
        start = model.start(init)
        idx = slice(None) if mask is None else np.flatnonzero(mask)
        if start is None:
            n = self.n if mask is None else idx.size
            self.state[idx] = model.encode_state(random_zones(model, rng, n))
        else:
            self.state[idx] = self._init_state if init is None else self.model.encode_state(start)
        self.odometer[idx] = 0.0
        self.steps[idx] = 0

    def step(self, actions: np.ndarray, rng: Generators) -> StepOutcome:
        """Step every robot with per-leg ``actions [n, n_legs]``; ``state`` and ``odometer``
        become new arrays.

        The actions must be valid (integers in ``[0, n_actions)``): the environments check what
        their users give them once, so that this hot path does not check it again.

        Returns:
            Every robot's reward, clicks walked and fall.
        """
        return self._advance(actions, None, rng)

    def step_joint(self, joint_actions: np.ndarray, rng: Generators) -> StepOutcome:
        """Step every robot with valid joint action indices ``[n]`` (the centralized view)."""
        return self._advance(None, joint_actions, rng)

    def step_one(self, joint_action: int, rng: np.random.Generator) -> tuple[float, float, bool]:
        """Step a batch of one robot with a valid joint action, with the same draws and the same
        results as :meth:`step_joint`.

        It is the scalar fast path of a single env over the tables: it repeats, on Python
        scalars, :meth:`_failed`'s cleared bits and :func:`odometer_reward` (tested equal to
        them).

        Returns:
            ``(reward, clicks, fallen)`` as Python scalars.
        """
        if self.n != 1 or self._scalar is None:
            outcome = self.step_joint(np.array([joint_action], dtype=np.int64), rng)
            return float(outcome.reward[0]), float(outcome.clicks[0]), bool(outcome.fallen[0])
        next_state, outcome_code, outcome_clicks, outcome_fallen, n_joint, fall_clicks = (
            self._scalar
        )
        config = self.model.config
        if self.failures is not None:
            joint_action = self._failed(joint_action, self.failures.draw_one(rng))
        flat = int(self.state[0]) * n_joint + joint_action
        self.state[0] = next_state[flat]
        code = outcome_code[flat]
        clicks, fallen = outcome_clicks[code], outcome_fallen[code]
        self.steps[0] += 1
        if config.slip_std > 0:
            clicks = clicks * (1.0 + config.slip_std * rng.standard_normal())
        before = float(self.odometer[0])
        odometer = before + clicks
        self.odometer[0] = odometer
        if config.odometer == "integer":
            reward = float(math.floor(odometer) - math.floor(before))
        else:
            reward = clicks
        return reward - fall_clicks * fallen, clicks, fallen

    def _failed(self, joint, masks):
        """Return the joint actions ``joint`` (an int, or ``[n]``) with the legs of the failure
        ``masks`` (alike) taking their zones' stay action instead."""
        if self._failing_clears_bits:
            return joint & ~masks
        model = self.model
        actions = model.failed_actions(
            self.zones, model.decode_action(joint), self.failures.bits(masks)
        )
        return model.encode_action(actions)

    def _advance(self, actions, joint_actions, rng) -> StepOutcome:
        model, config = self.model, self.model.config
        fail = None if self.failures is None else self.failures.draw(rng, self.n)
        if self.tables is not None:
            joint = model.encode_action(actions) if joint_actions is None else joint_actions
            if fail is not None:
                joint = self._failed(joint, fail)
            flat = self.state * model.n_joint_actions + joint
            self.state = self.tables.next_state.ravel().take(flat).astype(np.int64)
            outcome = self.tables.outcome.ravel().take(flat).astype(np.intp)
            clicks = self.tables.outcome_clicks[outcome]
            fallen = self.tables.outcome_fallen[outcome]
        else:
            actions = model.decode_action(joint_actions) if actions is None else actions
            fail = None if fail is None else self.failures.bits(fail)
            next_zones, strokes, fallen = model.step(self.zones, actions, fail)
            self.state = model.encode_state(next_zones)
            clicks = model.clicks(strokes)
        if config.slip_std > 0:
            clicks = clicks * (1.0 + config.slip_std * slip_draws(rng, self.n))
        self.odometer, reward = odometer_reward(model, self.odometer, clicks, fallen)
        self.steps += 1
        return StepOutcome(reward=reward, clicks=clicks, fallen=fallen)
