"""The oracle student's data: episodes driven by the cascade (plus the student), every state
labelled with the privileged oracle's action minus the cascade's (``ucpr oracle-student``)."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from ucpr_gym.training.frame_stack import ObservationHistory

__all__ = ["collect_student_data"]


def collect_student_data(
    env: Any,
    seeds: Sequence[int],
    n_stack: int,
    student: Callable[[np.ndarray], np.ndarray] | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[float]]:
    """One episode per seed; every state labelled with ``clip(oracle − cascade, ±1)``.

    ``student`` (stacked observation → residual action) drives with the cascade
    (``clip(cascade + student, ±1)``, as ``agents.evaluate`` runs the model); without it the
    cascade drives alone. Returns (stacked observations, labels, episode index, RMS tracking error
    of each episode in m).
    """
    from ucpr_gym.baselines.oracle import OracleFeedforward
    from ucpr_gym.baselines.tracking import CascadeController

    history = ObservationHistory(env.observation_space, n_stack)
    xs, ys, eps, rms = [], [], [], []
    for i, seed in enumerate(seeds):
        obs, info = env.reset(seed=int(seed))
        oracle, cascade = OracleFeedforward.for_env(env), CascadeController.for_env(env)
        oracle.reset()
        cascade.reset()
        history.reset()
        done, errors = False, []
        while not done:
            seen = history(obs)
            base = cascade.act(obs, info)
            teacher = oracle.act(obs, info)
            label = np.clip(teacher - base, -1.0, 1.0)
            xs.append(seen)
            ys.append(label)
            eps.append(i)
            action = base if student is None else np.clip(base + student(seen), -1.0, 1.0)
            obs, _, terminated, truncated, info = env.step(np.asarray(action, np.float32))
            errors.append(float(info["tracking_error_m"]))
            done = terminated or truncated
        rms.append(float(np.sqrt(np.mean(np.square(errors)))))
    return (
        np.asarray(xs, np.float32),
        np.asarray(ys, np.float32),
        np.asarray(eps, np.int64),
        rms,
    )
