"""The oracle student's data: episodes driven by its base controller (the ``cascade`` or the
``calibrating_cascade``, plus the student), every state labelled with the privileged oracle's
action minus the base's (``ucpr oracle-student``)."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from ucpr_gym.baselines.oracle import OracleFeedforward
from ucpr_gym.training.progress import progress
from ucpr_gym.training.sb3.environments import make_controller
from ucpr_gym.training.sb3.frame_stack import ObservationHistory

__all__ = ["collect_student_data"]


def collect_student_data(
    env: Any,
    seeds: Sequence[int],
    n_stack: int,
    student: Callable[[np.ndarray], np.ndarray] | None = None,
    base: str = "cascade",
    forget: Sequence[str] = (),
    shown: str | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[float]]:
    """One episode per seed; every state labelled with ``clip(oracle − base, ±1)``; the
    oracle planned without the ``forget`` groups of its knowledge
    (:class:`~ucpr_gym.baselines.oracle.OracleFeedforward`'s ``forget``).

    ``base``: the scripted controller the student is a residual on (a name of
    :data:`~ucpr_gym.training.sb3.factory.RESIDUAL_BASES`). ``student`` (stacked observation →
    residual action) drives with it (``clip(base + student, ±1)``, as ``agents.evaluate``
    runs the model); without it the base drives alone. Returns (stacked observations, labels,
    episode index, RMS tracking error of each episode in m). ``shown``: the name of a
    progress bar over the episodes on stderr (None: no bar).
    """
    history = ObservationHistory(env.observation_space, n_stack)
    controller = make_controller(base, env)
    xs, ys, eps, rms = [], [], [], []
    for i, seed in enumerate(progress(seeds, shown or "", "episode", shown is not None)):
        obs, info = env.reset(seed=int(seed))
        oracle = OracleFeedforward(env, forget=forget)
        oracle.reset()
        controller.reset()
        history.reset()
        done, errors = False, []
        while not done:
            seen = history(obs)
            base_action = controller.act(obs, info)
            teacher = oracle.act(obs, info)
            label = np.clip(teacher - base_action, -1.0, 1.0)
            xs.append(seen)
            ys.append(label)
            eps.append(i)
            action = (
                base_action if student is None else np.clip(base_action + student(seen), -1.0, 1.0)
            )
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
