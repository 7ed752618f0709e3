"""Expert rollouts for imitation: run episodes and label every state with the expert's action.

Behaviour cloning lets the expert drive; DAgger lets the policy drive and still asks the expert.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = ["Rollouts", "collect"]


@dataclass
class Rollouts:
    """States visited, the expert's action in each, and per-episode outcomes."""

    obs: np.ndarray
    expert_action: np.ndarray
    episode: np.ndarray  # index of the episode each sample belongs to
    reward: np.ndarray  # reward of the step taken from each observation
    returns: list[float]
    successes: list[bool]


def collect(
    env: Any,
    expert: Any,
    seeds: Sequence[int],
    driver: Callable[[np.ndarray], np.ndarray] | None = None,
) -> Rollouts:
    """Run one episode per seed; label every observation with ``expert.act``.

    ``driver`` (observation → action) steps the env instead of the expert (DAgger); the
    expert is still asked at every step, so a stateful expert (a planner that holds its
    target) keeps its state along the driver's states. DAgger labels are only consistent when
    the expert's action is a function of what the policy observes: the ``pid`` integrator's
    action depends on its integral, which the observation holds only while the pid itself
    drives (measured on UCPR-v0: validation MSE 8e-6 after plain cloning, 0.19 after two
    DAgger rounds), so clone it with ``--dagger 0``.
    """
    obs_l, act_l, ep_l, rew_l, returns, successes = [], [], [], [], [], []
    start = 0
    for i, seed in enumerate(seeds):
        obs, info = env.reset(seed=int(seed))
        expert.reset()
        done, ret = False, 0.0
        while not done:
            label = np.asarray(expert.act(obs, info), dtype=np.float32)
            obs_l.append(obs)
            act_l.append(label)
            action = label if driver is None else driver(obs)
            obs, r, term, trunc, info = env.step(action)
            rew_l.append(float(r))
            ret += float(r)
            done = term or trunc
        ep_l.append(np.full(len(obs_l) - start, i))
        start = len(obs_l)
        returns.append(ret)
        successes.append(bool(info.get("is_success", False)))
    return Rollouts(
        np.asarray(obs_l, np.float32),
        np.asarray(act_l, np.float32),
        np.concatenate(ep_l),
        np.asarray(rew_l),
        returns,
        successes,
    )
