"""``UCPR-v0``'s task over a leading batch axis: action scaling, observation, reward, episode end.

:class:`TrackingTask` holds the env's settings and nothing that changes during an episode;
its methods are pure functions of plain arrays whose leading axes are a batch (``(...)``:
``()`` for one env, ``(N,)`` for N robots). The PyBullet env and a batched backend call the
same methods, so they differ only in who integrates the physics::

    task = TrackingTask(dt_s=0.02, lookahead_s=(0.1, 0.3), lookahead_steps=(5, 15), ...)
    task.layout                                        # ObservationLayout (names, slices)
    task.next_correction(correction_m, action)         # (...,3): δ ← clip(δ + a·rate·dt, ±max)
    task.action_for_correction(target_m, correction_m) # (...,3): the inverse (clipped to ±1)
    # (also module functions next_correction / action_for_correction with explicit limits)
    task.winch_command(command_m, cable_vectors_m, cable_length_m, stretch, correction_m)
                                                       # (...,3) winch rest-length command
    task.observation(p_meas_m, p_meas_before_m, p_ref_obs_m, p_ref_before_m, p_ref_ahead_m,
                     tension_meas_n, rest_length_m, rest_length_ref_m, previous_action,
                     correction_m, t_s)                # (..., size) float32, clipped
    task.reward_terms(error_m, tension_min_n, tension_rate_n_s, n_slack, action,
                      previous_action)                 # dict name -> (...), without "failure"
    task.terminated(overload, slack_run, error_m)      # (...) bool
    task.reward(terms, terminated)                     # (reward (...), terms incl. "failure")
    task.truncated(k, terminated)                      # (...) bool
    task.is_success(truncated, slack_steps, rms_error_m)  # (...) bool

Shapes: ``p_ref_ahead_m`` is (..., len(lookahead_s), 3), the reference at
``min(k + lookahead_steps[j], episode_steps)``; ``cable_vectors_m`` is (..., cable, xyz);
``overload`` is per cable (..., 3). The slack run and tracking error come from
:mod:`ucpr_gym.envs.episode`, the reward terms from :mod:`ucpr_gym.envs.rewards`.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import cached_property
from typing import ClassVar

import numpy as np

from ucpr_gym.envs import episode, rewards
from ucpr_gym.envs.layout import CABLES, XYZ, ObservationLayout, lookahead_group

__all__ = [
    "ERR_SCALE_M",
    "LENGTH_SCALE_M",
    "LOOKAHEAD_SCALE_M",
    "OBS_CLIP",
    "RATE_SCALE_M_S",
    "REWARD_DEFAULTS",
    "TENSION_RATE_SCALE_N_S",
    "TrackingTask",
    "action_for_correction",
    "next_correction",
    "tracking_layout",
]

#: Every observation entry is clipped to ±OBS_CLIP.
OBS_CLIP = 10.0
#: Observation scales (and the tracking reward's error scale, ERR_SCALE_M).
ERR_SCALE_M = 0.005
RATE_SCALE_M_S = 0.05
LOOKAHEAD_SCALE_M = 0.05
LENGTH_SCALE_M = 0.005
#: Scale of the tension_smoothness reward term.
TENSION_RATE_SCALE_N_S = 50.0
REWARD_DEFAULTS = {
    "tracking": 1.0,
    "tension_margin": 1.0,
    "slack": 10.0,
    "tension_smoothness": 0.05,
    "action_smoothness": 0.1,
    "failure": 100.0,
}


def next_correction(
    correction_m: np.ndarray, action: np.ndarray, max_step_m: float, max_correction_m: float
) -> np.ndarray:
    """The correction after ``action`` (the one place actions are scaled):
    ``δ ← clip(δ + a · max_step, ±max_correction)`` with ``max_step = rate_max · dt``."""
    return np.clip(correction_m + action * max_step_m, -max_correction_m, max_correction_m)


def action_for_correction(
    target_m: np.ndarray, correction_m: np.ndarray, max_step_m: float
) -> np.ndarray:
    """The action that moves δ = ``correction_m`` to ``target_m`` in one step (inverse of
    :func:`next_correction`): exact when the target is within one step and the correction
    range, else clipped to ±1 (the most the rate limit allows)."""
    return np.clip((target_m - correction_m) / max_step_m, -1.0, 1.0)


def tracking_layout(lookahead_s: tuple[float, ...], action_mode: str) -> ObservationLayout:
    """The observation layout of ``UCPR-v0`` (groups in the order of its docstring table)."""
    axes = XYZ if action_mode == "cartesian" else CABLES
    groups = [ObservationLayout.triple("err"), ObservationLayout.triple("err_rate")]
    seen: set[str] = set()
    for j, h in enumerate(lookahead_s):
        name = lookahead_group(h)
        name = name if name not in seen else f"{name}_{j}"
        seen.add(name)
        groups.append(ObservationLayout.triple(name))
    groups += [
        ObservationLayout.triple("tension", CABLES),
        ObservationLayout.triple("winch_length", CABLES),
        ObservationLayout.triple("prev_action", axes),
        ObservationLayout.triple("correction", axes),
        ("phase", ("phase_sin", "phase_cos")),
    ]
    return ObservationLayout(groups)


@dataclass(frozen=True, eq=False)
class TrackingTask(episode.TaskRules):
    """Settings of one ``UCPR-v0`` task and its per-step computations (module docstring)."""

    dt_s: float
    lookahead_s: tuple[float, ...]
    lookahead_steps: tuple[int, ...]
    action_mode: str
    max_correction_m: float
    max_correction_rate_m_s: float
    tension_safe_n: float
    weight_n: float
    max_error_m: float
    max_slack_steps: int
    episode_steps: int
    loop_duration_s: float
    success_rms_m: float
    weights: Mapping[str, float] = field(default_factory=lambda: dict(REWARD_DEFAULTS))
    obs_clip: ClassVar[float] = OBS_CLIP

    @cached_property
    def layout(self) -> ObservationLayout:
        return tracking_layout(self.lookahead_s, self.action_mode)

    # --- action scaling (the one place) ------------------------------------------------------

    def next_correction(self, correction_m: np.ndarray, action: np.ndarray) -> np.ndarray:
        """:func:`next_correction` with this task's rate step and limit."""
        return next_correction(
            correction_m, action, self.max_correction_rate_m_s * self.dt_s, self.max_correction_m
        )

    def action_for_correction(self, target_m: np.ndarray, correction_m: np.ndarray) -> np.ndarray:
        """:func:`action_for_correction` with this task's rate step."""
        return action_for_correction(
            target_m, correction_m, self.max_correction_rate_m_s * self.dt_s
        )

    def winch_command(
        self,
        command_m: np.ndarray,
        cable_vectors_m: np.ndarray,
        cable_length_m: np.ndarray,
        stretch: np.ndarray,
        correction_m: np.ndarray,
    ) -> np.ndarray:
        """Winch commands (...,3) from the feedforward's and the correction δ.

        ``cable``: δ adds to the winch commands. ``cartesian``: the commanded position moves
        by δ, so each cable vector A − B shortens by δ (exact inverse kinematics) and the
        rest length changes by the length change times the feedforward's ``L0 / L``.
        """
        if self.action_mode == "cable":
            return command_m + correction_m
        moved = np.sqrt(np.sum((cable_vectors_m - correction_m[..., None, :]) ** 2, axis=-1))
        return command_m + (moved - cable_length_m) * stretch

    # --- observation -------------------------------------------------------------------------

    def observation(
        self,
        p_meas_m: np.ndarray,
        p_meas_before_m: np.ndarray,
        p_ref_obs_m: np.ndarray,
        p_ref_before_m: np.ndarray,
        p_ref_ahead_m: np.ndarray,
        tension_meas_n: np.ndarray,
        rest_length_m: np.ndarray,
        rest_length_ref_m: np.ndarray,
        previous_action: np.ndarray,
        correction_m: np.ndarray,
        t_s: np.ndarray,
    ) -> np.ndarray:
        """The scaled, clipped observation (..., layout.size) float32.

        ``p_meas_m`` / ``p_meas_before_m`` are the (delayed) position measurements of this
        and the previous step and ``p_ref_obs_m`` / ``p_ref_before_m`` the reference at
        their steps; the lookahead is taken from the latest measurement ``p_meas_m``.
        """
        sl = self.layout.slices
        obs = np.empty((*np.shape(p_meas_m)[:-1], self.layout.size))
        err = p_meas_m - p_ref_obs_m
        obs[..., sl["err"]] = err / ERR_SCALE_M
        obs[..., sl["err_rate"]] = (err - (p_meas_before_m - p_ref_before_m)) / (
            self.dt_s * RATE_SCALE_M_S
        )
        start = sl["err_rate"].stop
        n_look = 3 * len(self.lookahead_s)
        obs[..., start : start + n_look] = (
            (p_ref_ahead_m - p_meas_m[..., None, :]) / LOOKAHEAD_SCALE_M
        ).reshape(*obs.shape[:-1], n_look)
        obs[..., sl["tension"]] = tension_meas_n / self.weight_n
        obs[..., sl["winch_length"]] = (rest_length_m - rest_length_ref_m) / LENGTH_SCALE_M
        obs[..., sl["prev_action"]] = previous_action
        obs[..., sl["correction"]] = correction_m / self.max_correction_m
        phase = 2 * np.pi * (t_s % self.loop_duration_s) / self.loop_duration_s
        i = sl["phase"].start
        obs[..., i], obs[..., i + 1] = np.sin(phase), np.cos(phase)
        return np.clip(obs, -OBS_CLIP, OBS_CLIP).astype(np.float32)

    # --- reward and episode end --------------------------------------------------------------

    def reward_terms(
        self,
        error_m: np.ndarray,
        tension_min_n: np.ndarray,
        tension_rate_n_s: np.ndarray,
        n_slack: np.ndarray,
        action: np.ndarray,
        previous_action: np.ndarray,
    ) -> dict[str, np.ndarray]:
        """Every reward term but ``failure`` (added by :meth:`reward`), each (...)."""
        return {
            "tracking": rewards.tracking(error_m, ERR_SCALE_M),
            "tension_margin": rewards.tension_margin(tension_min_n, self.tension_safe_n),
            "slack": rewards.slack(n_slack),
            "tension_smoothness": rewards.tension_smoothness(
                tension_rate_n_s, TENSION_RATE_SCALE_N_S
            ),
            "action_smoothness": rewards.action_smoothness(action, previous_action),
        }

    def terminated(
        self, overload: np.ndarray, slack_run: np.ndarray, error_m: np.ndarray
    ) -> np.ndarray:
        """Overload in the step, slack lasting ``max_slack_steps`` or the track lost (...)."""
        return episode.failed(overload, slack_run, self.max_slack_steps, error_m, self.max_error_m)

    def is_success(
        self, truncated: np.ndarray, slack_steps: np.ndarray, rms_error_m: np.ndarray
    ) -> np.ndarray:
        """Loops done with no slack step and an RMS tracking error below ``success_rms_m``."""
        return truncated & (slack_steps == 0) & (rms_error_m < self.success_rms_m)
