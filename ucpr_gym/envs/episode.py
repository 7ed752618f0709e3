"""Episode rules shared by the UCPR tasks, over a leading batch axis.

Pure functions of plain arrays (batch shape ``(...)``: ``()`` for one env, ``(N,)`` for N);
the single PyBullet envs and a batched backend call the same ones:

- :func:`tracking_error` ``(p_m (...,3), p_ref_m (...,3)) -> (...)`` — |p − p_ref|.
- :func:`tension_rate` ``(tension_n, previous_tension_n, dt_s) -> (...,3)``.
- :func:`slack_count` ``(slack (...,3) bool) -> (...) int`` — cables slack in the step.
- :func:`next_slack_run` ``(slack_run (...), n_slack (...)) -> (...)`` — steps in a row
  with a slack cable.
- :func:`failed` ``(overload (...,3), slack_run, max_slack_steps, error_m, max_error_m)
  -> (...) bool`` — overload, a slack run of ``max_slack_steps`` or a lost track.
- :func:`truncated` ``(k, episode_steps, terminated) -> (...) bool``.
- :class:`TaskRules`: the weighted reward sum with the ``failure`` term and the truncation
  rule, shared by every task class (which provides ``weights`` and ``episode_steps``).
"""

from __future__ import annotations

import numpy as np

from ucpr_gym.envs import rewards

__all__ = [
    "failed",
    "next_slack_run",
    "slack_count",
    "tension_rate",
    "tracking_error",
    "truncated",
]


def tracking_error(p_m: np.ndarray, p_ref_m: np.ndarray) -> np.ndarray:
    """Euclidean distance |p − p_ref| (...) of (..., 3) positions."""
    d = p_m - p_ref_m
    return np.sqrt(np.vecdot(d, d))


def tension_rate(tension_n: np.ndarray, previous_tension_n: np.ndarray, dt_s: float) -> np.ndarray:
    """Finite-difference tension rate (T − T_prev) / dt (..., 3)."""
    return (tension_n - previous_tension_n) / dt_s


def slack_count(slack: np.ndarray) -> np.ndarray:
    """Number of cables that went slack in the step (...) from the per-cable flags."""
    return np.asarray(slack).sum(axis=-1)


def next_slack_run(slack_run: np.ndarray, n_slack: np.ndarray) -> np.ndarray:
    """Steps in a row with a slack cable, after a step with ``n_slack`` slack cables."""
    return (slack_run + 1) * (n_slack > 0)


def failed(
    overload: np.ndarray,
    slack_run: np.ndarray,
    max_slack_steps: int,
    error_m: np.ndarray,
    max_error_m: float,
) -> np.ndarray:
    """Failure (...) bool: a cable overloaded in the step, a slack run of ``max_slack_steps``
    steps, or a tracking error above ``max_error_m``."""
    over = np.asarray(overload).any(axis=-1)
    return over | (slack_run >= max_slack_steps) | (error_m > max_error_m)


def truncated(k: np.ndarray, episode_steps: int, terminated: np.ndarray) -> np.ndarray:
    """The episode's steps are done (``k ≥ episode_steps``) and it did not terminate."""
    return (np.asarray(k) >= episode_steps) & np.logical_not(terminated)


class TaskRules:
    """The reward sum and truncation of a task with ``weights`` and ``episode_steps``."""

    weights: dict[str, float]
    episode_steps: int

    def reward(
        self, terms: dict[str, np.ndarray], terminated: np.ndarray
    ) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        """``(Σ w_k · term_k, terms)`` with the ``failure`` term added to ``terms``."""
        terms["failure"] = rewards.failure(terminated)
        return rewards.weighted_sum(terms, self.weights), terms

    def truncated(self, k: np.ndarray, terminated: np.ndarray) -> np.ndarray:
        """The episode's steps (its loops) are done and it did not terminate (...)."""
        return truncated(k, self.episode_steps, terminated)
