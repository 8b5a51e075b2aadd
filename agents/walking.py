"""Controllers scored by walking them on an env's own robots: the GA's fitness on a body whose
dynamics are not the kinematic model's (the MuJoCo physics), where no exact fitness exists."""

from __future__ import annotations

import numpy as np

from hexapod_envs import validation as check
from hexapod_envs.walking import walk


class Walks:
    """Walk many joint policies at once from a fixed sample of starts.

    ``starts`` joint states are drawn once, uniformly, from ``seed``; every policy walks ``steps``
    decision steps from each (:func:`hexapod_envs.walking.walk`), on robots made like the env's
    (``env.make_robots``), with a generator seeded ``seed`` for whatever the robots draw: the
    same policy scores the same at every call (common random numbers), so that selection
    compares controllers, not luck.

    Args:
        env: a hexapod env with ``model`` and ``make_robots``.
        starts: how many starts each policy walks from, at least 1.
        steps: decision steps of each walk, at least 1.
        seed: the seed of the starts and of the robots' draws (None: 0).

    Raises:
        ValueError: ``starts`` or ``steps`` below 1 (named ``walk_starts``, ``walk_steps``).
    """

    def __init__(self, env, starts: int, steps: int, seed: int | None) -> None:
        self.env = env
        self.model = env.model
        self.n_starts = check.integer("walk_starts", starts, 1)
        self.steps = check.integer("walk_steps", steps, 1)
        self.seed = 0 if seed is None else seed
        rng = np.random.default_rng(self.seed)
        self.starts = rng.integers(0, self.model.n_states, size=self.n_starts)
        self._robots = None

    def walk(self, policies: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Walk joint policies ``[P, n_states]`` from every start.

        Returns:
            Each policy's mean reward per step (clicks, falls penalised) over its walks ``[P]``,
            and the joint state each walk ends in ``[P, starts]``.
        """
        n_policies = len(policies)
        n = n_policies * self.n_starts
        if self._robots is None or self._robots.n != n:
            self._robots = self.env.make_robots(n)
        robots, rng = self._robots, np.random.default_rng(self.seed)
        start_of = np.tile(np.arange(self.n_starts), n_policies)
        for i, state in enumerate(self.starts.tolist()):
            robots.reset(rng, self.model.decode_state(state), start_of == i)
        policy_of = np.repeat(np.arange(n_policies), self.n_starts)
        walked = walk(robots, policies, self.steps, rng, policy_of=policy_of)
        mean = walked.mean_reward.reshape(n_policies, self.n_starts).mean(axis=1)
        return mean, walked.states[-1].reshape(n_policies, self.n_starts).copy()
