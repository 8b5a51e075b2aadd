"""Reference controllers of the body's continuous face: what learners there are measured against.

- :class:`ZonePostureController`: a joint zone policy (the DP tripod) driven through the zones'
  postures, phased as a discrete decision step is: the discrete face replayed on the continuous
  one.
- :class:`SinusoidalTripod`: a central pattern generator, one phase per alternating leg group
  (:attr:`~hexapod_envs.morphology.Morphology.alternating_groups`), no zones at all.

Both map the legs' observations of :class:`~hexapod_envs.physics.continuous.ContinuousBody`
(:meth:`__call__`: the per-leg observation dict to the per-leg action dict) and are reset with
the env (:meth:`reset`). :func:`run_controller` walks one on an env and reports its speed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hexapod_envs import validation as check
from hexapod_envs.physics.continuous import ContinuousBody, PhysicsContinuousParallelEnv
from hexapod_envs.physics.postures import LIFT, SWING, swing_front


class ZonePostureController:
    """Drive a joint zone ``policy`` (``[n_states]`` joint actions, the model's basis) through the
    zones' postures.

    At each decision (every ``frame_skip`` substeps) the legs' zones are measured from their own
    observed joint angles (the posture nearest, as on the discrete face), the policy's basis
    behaviours pick the target zones, and the servo targets are the discrete face's phased ones
    (:meth:`~hexapod_envs.physics.postures.Postures.targets`): the first targets until
    ``phase_delay`` of the decision period has passed, the target postures after. With a control
    period that divides the phase switch and the decision period, the servos see exactly what
    the discrete face sets.

    Raises:
        ValueError: the control period does not divide ``phase_delay * frame_skip`` and
            ``frame_skip`` substeps, or ``policy`` is not a joint policy of the model.
    """

    def __init__(self, body: ContinuousBody, policy: np.ndarray) -> None:
        model, params = body.model, body.robots.params
        self.body, self.model = body, model
        self.policy = check.index_array("policy", policy, (model.n_states,), model.n_joint_actions)
        switch = round(params.phase_delay * params.frame_skip)
        if params.frame_skip % body.substeps or switch % body.substeps:
            raise ValueError(
                f"control_period: expected a divisor of the phase switch ({switch} substeps) and "
                f"of the decision period ({params.frame_skip} substeps) to replay zone postures, "
                f"got {body.substeps} substeps"
            )
        self.per_decision = params.frame_skip // body.substeps
        self.first = switch // body.substeps  # control periods of the first targets
        self.postures = body.robots.postures
        self.reset()

    def reset(self) -> None:
        """Start at a decision."""
        self._count = 0
        self._targets: np.ndarray | None = None
        self._zones = np.asarray(self.body.robots.zones[0])

    def __call__(self, observations: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        """The legs' actions for their observations."""
        names = self.model.morphology.names
        if self._count % self.per_decision == 0:
            angles = np.stack([observations[name][:2] for name in names]).astype(np.float64)
            zones = self.postures.measure(angles, self._zones)
            state = self.model.encode_state(zones[None])[0]
            actions = self.model.decode_action(self.policy[state : state + 1])
            self._zones = self.model.next_zones(zones[None], actions, None)[0]
            self._targets = self.postures.targets(zones, self._zones)
        phase = int(self._count % self.per_decision >= self.first)
        self._count += 1
        actions = self.body.actions(self._targets[:, phase]).astype(np.float32)
        return dict(zip(names, actions, strict=True))


class SinusoidalTripod:
    """A central pattern generator tripod: every leg of group ``g`` (the alternating groups)
    follows the phase ``theta = 2 pi t / period + pi g``, its swing target ``swing_amplitude *
    cos(theta)`` (in units of the front posture's swing: 1 strokes exactly the zones' stroke)
    and its lift target ``lift_angle * lift_amplitude * max(0, -sin(theta))``: a foot down
    strokes from front to back while its phase runs from 0 to pi, and is carried forward lifted
    for the other half. ``t`` is the time at the end of the control period the action is held
    for, counted from :meth:`reset`.

    The defaults were tuned on the default body (3 pairs, 0.02 s control period, 30 s from
    ``BCBCBC``): at the zones' stroke and lift the speed peaks near a 0.6 s cycle (5.48 clicks
    per decision period, the DP tripod 5.29; 0.9 s: 5.23; 1.2 s: 4.66); a longer stroke walks
    faster (1.3 strokes: 6.88) but past the zones' stroke, which the DP tripod is held to.

    Args:
        body: the continuous body it drives.
        period: seconds per gait cycle (positive).
        swing_amplitude: the swing amplitude in front-posture swings (positive, at most 2: the
            servo's range).
        lift_amplitude: the lift amplitude in ``lift_angle`` s (positive; the servo's range
            caps it).
    """

    def __init__(
        self,
        body: ContinuousBody,
        period: float = 0.6,
        swing_amplitude: float = 1.0,
        lift_amplitude: float = 1.0,
    ) -> None:
        self.body = body
        self.period = check.number("period", period, 0.0, low_open=True)
        self.swing_amplitude = check.number(
            "swing_amplitude", swing_amplitude, 0.0, 2.0, low_open=True
        )
        self.lift_amplitude = check.number("lift_amplitude", lift_amplitude, 0.0, low_open=True)
        self._step = 0

    def reset(self) -> None:
        """Restart the clock."""
        self._step = 0

    def targets(self, step: int) -> np.ndarray:
        """Return ``[n_legs, 2]`` the servo targets held through control period ``step`` (from
        0)."""
        body = self.body
        params = body.robots.params
        t = (step + 1) * body.control_period
        groups = body.model.morphology.alternating_groups
        theta = 2 * math.pi * t / self.period + math.pi * groups
        targets = np.empty((body.model.n_legs, 2))
        targets[:, SWING] = self.swing_amplitude * swing_front(params) * np.cos(theta)
        lift = params.lift_angle * self.lift_amplitude * np.maximum(0.0, -np.sin(theta))
        targets[:, LIFT] = lift
        return targets

    def __call__(self, observations: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        """The legs' actions (the observations are not needed: the clock drives the gait)."""
        actions = self.body.actions(self.targets(self._step)).astype(np.float32)
        self._step += 1
        return dict(zip(self.body.model.morphology.names, actions, strict=True))


@dataclass(frozen=True)
class ControlledWalk:
    """What a controller walked on a continuous env.

    Attributes:
        clicks: ``[T]`` clicks walked in each control period.
        fallen: ``[T]`` the control period fell.
        control_period: seconds per control period.
        decision_period: the discrete face's seconds per decision.
    """

    clicks: np.ndarray
    fallen: np.ndarray
    control_period: float
    decision_period: float

    @property
    def clicks_per_second(self) -> float:
        """Clicks walked per simulated second."""
        return float(self.clicks.sum() / (len(self.clicks) * self.control_period))

    @property
    def clicks_per_decision(self) -> float:
        """Clicks walked per decision period of the discrete face: its clicks/step to compare."""
        return self.clicks_per_second * self.decision_period


def run_controller(
    env: PhysicsContinuousParallelEnv, controller, periods: int, *, seed: int = 0, init=None
) -> ControlledWalk:
    """Reset ``env`` (``seed``; ``init`` as a reset option, if given) and the controller, and walk
    ``periods`` control periods (ignoring ``max_cycles``: the episode's truncation)."""
    check.integer("periods", periods, 1)
    options = None if init is None else {"init": init}
    observations, _ = env.reset(seed=seed, options=options)
    controller.reset()
    body = env.body
    clicks, fallen = [], []
    for _ in range(periods):
        outcome = body.step(np.stack([a for a in controller(observations).values()]))
        clicks.append(float(outcome.clicks[0]))
        fallen.append(bool(outcome.fallen[0]))
        observations = dict(zip(env.possible_agents, body.observations(), strict=True))
    params = body.robots.params
    return ControlledWalk(
        np.array(clicks), np.array(fallen), body.control_period, params.decision_period
    )
