"""The one implementation of the treadmill dynamics: a pure, vectorised step of a batch of robots
(:meth:`HexapodModel.step`), compiled for small robots into joint tables over every joint state and
joint action. The environments and the analysis are adapters over it.
"""

from __future__ import annotations

from functools import cached_property

import numpy as np

from hexapod_envs import validation as check
from hexapod_envs.config import HexapodConfig
from hexapod_envs.coupling import adjacency, egocentric_neighbours
from hexapod_envs.morphology import Morphology
from hexapod_envs.stability import SupportPolygon
from hexapod_envs.zones import FOOT_FRONT

MAX_TABLE_ENTRIES = 1 << 20
"""The environments step through compiled joint tables up to this many (state, action) entries."""
COMPILE_CHUNK = 1 << 13
"""(state, action) entries stepped at once while compiling: bounds the memory of the compilation."""


class JointTables:
    """The dynamics compiled over every joint state and joint action (mixed radix, L1 first).

    ``next_state [S, A]`` (uint16, or int32 past ``2 ** 16`` states) is the next joint state;
    ``outcome [S, A]`` (uint8 up to 16 legs) is a code into ``outcome_clicks`` (clicks walked,
    distance only) and ``outcome_fallen`` (the step falls). The codes number the outcomes that
    occur, in increasing order of clicks, falls first. Storage is 3 or 5 bytes per entry; the
    clicks stay exact float64.
    """

    def __init__(
        self,
        next_state: np.ndarray,
        outcome: np.ndarray,
        outcome_clicks: np.ndarray,
        outcome_fallen: np.ndarray,
    ) -> None:
        self.next_state = next_state
        self.outcome = outcome
        self.outcome_clicks = outcome_clicks
        self.outcome_fallen = outcome_fallen

    @classmethod
    def compile(cls, model: HexapodModel, progress_bar: bool = False) -> JointTables:
        """Step ``model`` over every (joint state, joint action), ``COMPILE_CHUNK`` entries at a
        time (on a tqdm bar if ``progress_bar``): the memory needed is the tables' own and a few
        MB."""
        n_states, n_actions = model.n_states, model.n_joint_actions
        # Every step's outcome is a fall (-inf) or n / d strokes with |n| <= d <= n_legs.
        strokes = np.concatenate([np.arange(-d, d + 1) / d for d in range(1, model.n_legs + 1)])
        keys = np.unique(np.append(model.clicks(strokes), -np.inf))
        next_state = np.empty((n_states, n_actions), np.uint16 if n_states <= 1 << 16 else np.int32)
        code_type = np.uint8 if len(keys) <= 256 else np.uint16
        outcome = np.empty((n_states, n_actions), dtype=code_type)
        occurs = np.zeros(len(keys), dtype=bool)
        actions = model.decode_action(np.arange(n_actions))
        rows = max(1, COMPILE_CHUNK // n_actions)
        blocks = [slice(i, min(i + rows, n_states)) for i in range(0, n_states, rows)]
        stepped = blocks
        if progress_bar:
            from tqdm.auto import tqdm

            stepped = tqdm(blocks, desc="joint tables", unit="block", leave=False)
        for block in stepped:
            zones = model.decode_state(np.arange(block.start, block.stop))
            z = np.repeat(zones, n_actions, axis=0)
            a = np.tile(actions, (len(zones), 1))
            next_zones, moved, fallen = model.step(z, a)
            key = np.where(fallen, -np.inf, model.clicks(moved))  # a fall walks no distance
            code = np.searchsorted(keys, key)
            if not np.array_equal(keys[np.minimum(code, len(keys) - 1)], key):
                raise RuntimeError("JointTables.compile: a step outcome is not n / d strokes")
            next_state[block] = model.encode_state(next_zones).reshape(len(zones), n_actions)
            outcome[block] = code.reshape(len(zones), n_actions)
            occurs[code] = True
        renumber = (np.cumsum(occurs) - 1).astype(code_type)  # the outcomes that occur, in order
        for block in blocks:
            outcome[block] = renumber[outcome[block]]
        values = keys[occurs]
        fallen = np.isneginf(values)
        return cls(next_state, outcome, np.where(fallen, 0.0, values), fallen)

    @cached_property
    def clicks(self) -> np.ndarray:
        """``[S, A]`` float64: clicks walked (distance only; the fall penalty is not included)."""
        return self.outcome_clicks[self.outcome]

    @cached_property
    def fallen(self) -> np.ndarray:
        """``[S, A]`` bool: the step falls."""
        return self.outcome_fallen[self.outcome]

    @property
    def nbytes(self) -> int:
        """Bytes of the compiled storage: ``clicks`` and ``fallen``, materialised from it on first
        use and cached, are not counted."""
        return (
            self.next_state.nbytes
            + self.outcome.nbytes
            + self.outcome_clicks.nbytes
            + self.outcome_fallen.nbytes
        )


class HexapodModel:
    """The compiled model of one configuration: per-leg transitions, stability, observations."""

    def __init__(self, config: HexapodConfig) -> None:
        self.config = config
        self.morphology = Morphology(config.n_pairs)
        self.discretization = config.discretization
        self.n_legs = self.morphology.n_legs
        self.n_zones = self.discretization.n_zones
        self.behaviours = config.behaviours
        self.n_actions = self.behaviours.n_actions
        self.n_states = self.n_zones**self.n_legs
        self.n_joint_actions = self.n_actions**self.n_legs
        self.state_radix = self.n_zones ** np.arange(self.n_legs - 1, -1, -1, dtype=np.int64)
        self.action_radix = self.n_actions ** np.arange(self.n_legs - 1, -1, -1, dtype=np.int64)

        zones = np.arange(self.n_zones)
        self.stay_action = self.behaviours.stay_action  # [Z]
        self.faults = self._parse_faults(config.faults)
        leg_next = np.repeat(self.behaviours.table[None], self.n_legs, axis=0)  # [L, Z, M]
        for leg, fault in self.faults.items():
            if fault == "stuck":
                leg_next[leg] = zones[:, None]
            else:
                leg_next[leg] = self.discretization.first_airborne
        self.leg_next = leg_next
        self._legs = np.arange(self.n_legs)
        self.lifted = np.array(
            [self.faults.get(j) == "lifted" for j in range(self.n_legs)], dtype=bool
        )

        foot = self.discretization.foot_code.astype(np.int64)
        self.foot_code = foot
        self.ground = foot != 0
        self.foot_front = (foot == FOOT_FRONT).astype(np.int64)  # a foot strokes from 1 to 0
        self.support = SupportPolygon(self.morphology.mounts)

        self.adjacency = adjacency(self.morphology, config.coupling)
        self.neighbours = egocentric_neighbours(self.morphology, self.adjacency)
        self.obs_sizes = np.array([len(nb) for nb in self.neighbours])
        weights = np.zeros((self.n_legs, self.n_legs), dtype=np.int64)
        for i, nb in enumerate(self.neighbours):
            weights[i, nb] = self.n_zones ** np.arange(len(nb) - 1, -1, -1)
        self.obs_weights = weights  # index observation of leg i = zones @ weights[i]
        self.init = self.parse_init(config.init)

    # -- options that need the morphology -------------------------------------------------------
    def _parse_faults(self, faults: dict[str, str]) -> dict[int, str]:
        return {self.morphology.leg_index(leg, "faults"): fault for leg, fault in faults.items()}

    def parse_init(self, init, option: str = "init") -> np.ndarray | None:
        """Return ``None`` for ``"random"``, else the ``[n_legs]`` initial zones (lifted legs held
        up)."""
        if isinstance(init, str):
            if init == "random":
                return None
            zones = self.discretization.parse(init, self.n_legs, option)
        else:
            try:
                zones = check.index_array(option, init, (self.n_legs,), self.n_zones)
            except ValueError:
                raise ValueError(
                    f"{option}: expected a zone string, 'random' or {self.n_legs} zone indices "
                    f"in [0, {self.n_zones}), got {init!r}"
                ) from None
        return self.hold_lifted(zones.copy())

    def start(self, init=None) -> np.ndarray | None:
        """Return the start of ``init`` (anything :meth:`parse_init` takes; the configured one if
        None): None for a random start, else the ``[n_legs]`` initial zones."""
        return self.init if init is None else self.parse_init(init)

    def hold_lifted(self, zones: np.ndarray) -> np.ndarray:
        """Put every leg with a ``"lifted"`` fault in the first airborne zone (in place)."""
        if self.lifted.any():
            zones[..., self.lifted] = self.discretization.first_airborne
        return zones

    # -- the dynamics ------------------------------------------------------------------------------
    def step(
        self, zones: np.ndarray, actions: np.ndarray, fail: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Return one synchronous step of a batch of robots.

        Args:
            zones: ``[N, n_legs]`` zone indices.
            actions: ``[N, n_legs]`` basis behaviours.
            fail: ``[N, n_legs]`` bool, the actions that fail (the leg stays), or None.

        Returns:
            ``next_zones [N, n_legs]``, ``strokes [N]``: the body's displacement in strokes
            (``STROKE`` body units each; 0 when the robot falls), and ``fallen [N]``.
        """
        next_zones = self.next_zones(zones, actions, fail)
        stance = self.ground[zones] & self.ground[next_zones]
        start, end = self.foot_code[zones] * stance, self.foot_code[next_zones] * stance
        stable = self.support.holds(start) & self.support.holds(end)
        # Strokes are counted in integers, so equal outcomes are equal floats whatever the legs.
        strokes = np.where(stance, self.foot_front[zones] - self.foot_front[next_zones], 0)
        n_stance = np.maximum(stance.sum(axis=1), 1)
        return next_zones, np.where(stable, strokes.sum(axis=1) / n_stance, 0.0), ~stable

    def failed_actions(
        self, zones: np.ndarray, actions: np.ndarray, fail: np.ndarray
    ) -> np.ndarray:
        """Return ``actions [N, n_legs]`` with the legs whose action fails (``fail [N, n_legs]``
        bool) taking their zone's (``zones [N, n_legs]``) stay action instead."""
        return np.where(fail, self.stay_action[zones], actions)

    def next_zones(
        self, zones: np.ndarray, actions: np.ndarray, fail: np.ndarray | None = None
    ) -> np.ndarray:
        """Return ``[N, n_legs]``: the zones the basis behaviours ``actions`` move the legs to from
        ``zones`` (the faults included), a leg whose action fails (``fail``, as in
        :meth:`failed_actions`; None: none fails) staying."""
        if fail is not None:
            actions = self.failed_actions(zones, actions, fail)
        return self.leg_next[self._legs, zones, actions]

    def basis_actions(
        self, zones: np.ndarray, after: np.ndarray, legs: np.ndarray | None = None, option="zones"
    ) -> np.ndarray:
        """Return the basis behaviour (the lowest, if several) that moves each leg from ``zones`` to
        ``after`` (arrays broadcasting together; ``legs`` defaults to all legs, in agent order,
        along the last axis); ValueError, naming ``option``, when none does."""
        legs = np.arange(self.n_legs) if legs is None else legs
        legs, zones, after = np.broadcast_arrays(legs, zones, after)
        moves = self.leg_next[legs, zones] == after[..., None]  # [..., M]
        possible = moves.any(axis=-1)
        if not possible.all():
            i = np.unravel_index(np.argmin(possible), possible.shape)
            names = self.discretization.names
            raise ValueError(
                f"{option}: no basis behaviour moves {self.morphology.names[legs[i]]} from zone "
                f"{names[zones[i]]} to {names[after[i]]}"
            )
        return moves.argmax(axis=-1)

    def clicks(self, strokes: np.ndarray) -> np.ndarray:
        """Body displacement (in strokes, as :meth:`step` returns it) as odometer clicks."""
        return strokes * self.config.clicks_per_stroke

    @property
    def fall_clicks(self) -> float:
        """The reward lost on a fall, in clicks."""
        return float(self.config.fall_penalty * self.config.clicks_per_stroke)

    # -- joint encodings -------------------------------------------------------------------------
    def encode_state(self, zones: np.ndarray) -> np.ndarray:
        """Joint state indices (int64) of zone indices ``[..., n_legs]`` (any integer dtype)."""
        return zones @ self.state_radix

    def decode_state(self, states: np.ndarray) -> np.ndarray:
        """Zone indices ``[..., n_legs]`` of joint state indices: the inverse of encode_state."""
        return (np.asarray(states)[..., None] // self.state_radix) % self.n_zones

    def encode_action(self, actions: np.ndarray) -> np.ndarray:
        """Joint action indices (int64) of per-leg actions ``[..., n_legs]`` (any integer
        dtype)."""
        return actions @ self.action_radix

    def decode_action(self, joint_actions: np.ndarray) -> np.ndarray:
        """Per-leg actions ``[..., n_legs]`` of joint action indices: the inverse of
        encode_action."""
        return (np.asarray(joint_actions)[..., None] // self.action_radix) % self.n_actions

    # -- observations ----------------------------------------------------------------------------
    def observe_index(self, zones: np.ndarray) -> np.ndarray:
        """Return ``[N, n_legs]``: each leg's observation as one index (mixed radix, self first)."""
        return zones @ self.obs_weights.T

    @cached_property
    def observation_table(self) -> np.ndarray | None:
        """``[S, n_legs]``: every leg's index observation of every joint state; None where that
        is more than ``MAX_TABLE_ENTRIES`` entries."""
        if self.n_states * self.n_legs > MAX_TABLE_ENTRIES:
            return None
        return self.observe_index(self.decode_state(np.arange(self.n_states)))

    def observe_zones(self, zones: np.ndarray, leg: int) -> np.ndarray:
        """Return ``[N, K_leg]``: the zones leg ``leg`` observes, in egocentric order."""
        return zones[..., self.neighbours[leg]]

    # -- compiled tables -------------------------------------------------------------------------
    @property
    def compilable(self) -> bool:
        """Whether the environments step this variant through :attr:`tables` (at most
        ``MAX_TABLE_ENTRIES`` entries); larger ones step through :meth:`step`."""
        return self.n_states * self.n_joint_actions <= MAX_TABLE_ENTRIES

    @cached_property
    def tables(self) -> JointTables:
        """The joint tables, compiled on first use and kept; a ``ValueError`` past
        ``MAX_TABLE_ENTRIES`` (:meth:`JointTables.compile` builds larger ones on request)."""
        if not self.compilable:
            raise ValueError(
                f"this variant has {self.n_states} joint states x {self.n_joint_actions} joint "
                f"actions, more than the {MAX_TABLE_ENTRIES} entries the environments compile "
                "into tables; step it with HexapodModel.step, or compile it with "
                "JointTables.compile"
            )
        return JointTables.compile(self)
