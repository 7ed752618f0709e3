"""``UCPR-Masts-v0``'s task over a leading batch axis: target scaling, observation, reward, end.

:class:`MastsTask` holds the env's settings (nothing that changes during an episode); its
methods are pure functions of plain arrays with leading batch axes ``(...)`` (``()`` for one
env, ``(N,)`` for N robots), called by the PyBullet env and by a batched backend alike::

    task = MastsTask(dt_s=0.02, lookahead_s=(0.5, 1.5, 3.0), lookahead_steps=(25, 75, 150),
                     max_obstacles=1, mast_low=..., mast_high=..., mast_rate=..., ...)
    task.layout                                    # ObservationLayout (names, slices)
    task.targets(action)                           # (...,6) mast targets, model coordinates
    task.action_for_targets(targets)               # (...,6) its inverse
    task.sim_targets(targets, mast_offset)         # (...,6) set-points the simulator gets
    task.measured_masts(mast_reading, mast_offset) # (...,6) encoders in model coordinates
    task.observation(p_meas_m, p_ref_m, p_ref_ahead_m, masts, previous_masts,
                     previous_action, obstacle_features, cable_clearance_m, tension_meas_n, k)
                                                   # (..., size) float32, clipped
    task.reward_terms(min_clearance_m, n_collisions, error_m, tension_min_n, mast_motion)
    task.terminated(overload, slack_run, error_m, n_collisions)   # (...) bool
    task.reward(terms, terminated)                 # (reward (...), terms incl. "failure")
    task.truncated(k, terminated)                  # (...) bool
    task.is_success(truncated, collided, slack_steps)             # (...) bool

Mast vectors are ordered θ1..3, H1..3 (``mast_offset`` the calibration error, the same
order); ``p_ref_ahead_m`` is (..., len(lookahead_s), 3) at ``min(k + lookahead_steps[j],
episode_steps)``; ``obstacle_features`` is (..., max_obstacles, 10) from
:func:`~ucpr_gym.envs.masts.feedforward.obstacle_features`; ``cable_clearance_m`` is the per
cable minimum distance (..., 3), inf without obstacles.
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
    "CLEARANCE_SCALE_M",
    "ERR_SCALE_M",
    "LOOKAHEAD_SCALE_M",
    "OBSTACLE_CENTRE_SCALE_M",
    "OBSTACLE_ENTRIES",
    "OBS_CLIP",
    "POSITION_SCALE_M",
    "REWARD_DEFAULTS",
    "MastsTask",
    "action_for_targets",
    "masts_layout",
    "targets_from_action",
]

#: Every observation entry is clipped to ±OBS_CLIP.
OBS_CLIP = 10.0
#: Observation scales (ERR_SCALE_M is also the tracking reward's error scale).
POSITION_SCALE_M = 0.2
ERR_SCALE_M = 0.005
LOOKAHEAD_SCALE_M = 0.1
CLEARANCE_SCALE_M = 0.1
#: Scale of an obstacle's centre in its features (that of ``obstacle_features``).
OBSTACLE_CENTRE_SCALE_M = 0.5
#: Names of the 10 features of one obstacle, in the order of ``obstacle_features``.
OBSTACLE_ENTRIES = (
    "mask",
    "dx",
    "dy",
    "dz",
    "half_x",
    "half_y",
    "half_z",
    "box",
    "cos_2yaw",
    "sin_2yaw",
)
REWARD_DEFAULTS = {
    "clearance": 1.0,
    "collision": 10.0,
    "tracking": 0.1,
    "tension_margin": 1.0,
    "mast_effort": 0.1,
    "failure": 100.0,
}
_MAST_JOINTS = ("angle_1", "angle_2", "angle_3", "height_1", "height_2", "height_3")


def targets_from_action(action: np.ndarray, low: np.ndarray, high: np.ndarray) -> np.ndarray:
    """Mast targets ``low + (a + 1)/2 · (high − low)`` (the one place actions are scaled):
    −1 is the low end of the travel, +1 the high end, 0 its middle (nominal)."""
    return low + 0.5 * (action + 1.0) * (high - low)


def action_for_targets(targets: np.ndarray, low: np.ndarray, high: np.ndarray) -> np.ndarray:
    """The action ``2 (target − low)/(high − low) − 1`` whose targets are ``targets``
    (inverse of :func:`targets_from_action`; in [−1, 1] for targets within the travel)."""
    return 2 * (targets - low) / (high - low) - 1


def masts_layout(lookahead_s: tuple[float, ...], max_obstacles: int) -> ObservationLayout:
    """The observation layout of ``UCPR-Masts-v0`` (groups in its docstring table's order)."""
    groups = [ObservationLayout.triple("p"), ObservationLayout.triple("err")]
    seen: set[str] = set()
    for j, h in enumerate(lookahead_s):
        name = lookahead_group(h)
        name = name if name not in seen else f"{name}_{j}"
        seen.add(name)
        groups.append(ObservationLayout.triple(name, XYZ))
    groups += [
        ObservationLayout.triple("mast", _MAST_JOINTS),
        ObservationLayout.triple("mast_rate", _MAST_JOINTS),
        ObservationLayout.triple("prev_action", _MAST_JOINTS),
    ]
    groups += [
        ObservationLayout.triple(f"obstacle_{j}", OBSTACLE_ENTRIES) for j in range(max_obstacles)
    ]
    groups += [
        ObservationLayout.triple("clearance", CABLES),
        ObservationLayout.triple("tension", CABLES),
        ("phase", ("phase_sin", "phase_cos")),
    ]
    return ObservationLayout(groups)


@dataclass(frozen=True, eq=False)
class MastsTask(episode.TaskRules):
    """Settings of one ``UCPR-Masts-v0`` task and its per-step computations (module doc)."""

    dt_s: float
    lookahead_s: tuple[float, ...]
    lookahead_steps: tuple[int, ...]
    max_obstacles: int
    mast_low: np.ndarray
    mast_high: np.ndarray
    mast_rate: np.ndarray
    safe_clearance_m: float
    tension_safe_n: float
    weight_n: float
    max_error_m: float
    max_slack_steps: int
    episode_steps: int
    terminate_on_collision: bool
    weights: Mapping[str, float] = field(default_factory=lambda: dict(REWARD_DEFAULTS))
    obs_clip: ClassVar[float] = OBS_CLIP

    @cached_property
    def layout(self) -> ObservationLayout:
        return masts_layout(self.lookahead_s, self.max_obstacles)

    @cached_property
    def effort_scale(self) -> np.ndarray:
        """The most a joint can move in one step (rate limit · dt), the mast_effort scale."""
        return self.mast_rate * self.dt_s

    # --- action scaling and mast coordinates -------------------------------------------------

    def targets(self, action: np.ndarray) -> np.ndarray:
        """:func:`targets_from_action` over this task's travel."""
        return targets_from_action(action, self.mast_low, self.mast_high)

    def action_for_targets(self, targets: np.ndarray) -> np.ndarray:
        """:func:`action_for_targets` over this task's travel."""
        return action_for_targets(targets, self.mast_low, self.mast_high)

    def sim_targets(self, targets: np.ndarray, mast_offset: np.ndarray) -> np.ndarray:
        """The simulator's set-points: the targets plus the (unknown) calibration error,
        clipped to the travel."""
        return np.clip(targets + mast_offset, self.mast_low, self.mast_high)

    @staticmethod
    def measured_masts(mast_reading: np.ndarray, mast_offset: np.ndarray) -> np.ndarray:
        """Encoder readings (θ1..3, H1..3) in the model's coordinates (calibration unknown)."""
        return mast_reading - mast_offset

    # --- observation -------------------------------------------------------------------------

    def observation(
        self,
        p_meas_m: np.ndarray,
        p_ref_m: np.ndarray,
        p_ref_ahead_m: np.ndarray,
        masts: np.ndarray,
        previous_masts: np.ndarray,
        previous_action: np.ndarray,
        obstacle_features: np.ndarray,
        cable_clearance_m: np.ndarray,
        tension_meas_n: np.ndarray,
        k: np.ndarray,
    ) -> np.ndarray:
        """The scaled, clipped observation (..., layout.size) float32 (module docstring)."""
        lay = self.layout
        sl = lay.slices
        obs = np.empty((*np.shape(p_meas_m)[:-1], lay.size))
        obs[..., sl["p"]] = p_meas_m / POSITION_SCALE_M
        obs[..., sl["err"]] = (p_meas_m - p_ref_m) / ERR_SCALE_M
        start = sl["err"].stop
        n_look = 3 * len(self.lookahead_s)
        obs[..., start : start + n_look] = (
            (p_ref_ahead_m - p_meas_m[..., None, :]) / LOOKAHEAD_SCALE_M
        ).reshape(*obs.shape[:-1], n_look)
        obs[..., sl["mast"]] = masts / self.mast_high
        obs[..., sl["mast_rate"]] = (masts - previous_masts) / self.dt_s / self.mast_rate
        obs[..., sl["prev_action"]] = previous_action
        feats = np.array(obstacle_features, dtype=float)
        feats[..., 1:4] -= np.where(
            feats[..., :1] > 0, p_meas_m[..., None, :] / OBSTACLE_CENTRE_SCALE_M, 0.0
        )
        start = sl["obstacle_0"].start
        obs[..., start : start + feats.shape[-2] * feats.shape[-1]] = feats.reshape(
            *obs.shape[:-1], -1
        )
        obs[..., sl["clearance"]] = np.minimum(cable_clearance_m / CLEARANCE_SCALE_M, OBS_CLIP)
        obs[..., sl["tension"]] = tension_meas_n / self.weight_n
        phase = 2 * np.pi * k / self.episode_steps
        i = sl["phase"].start
        obs[..., i], obs[..., i + 1] = np.sin(phase), np.cos(phase)
        return np.clip(obs, -OBS_CLIP, OBS_CLIP).astype(np.float32)

    # --- reward and episode end --------------------------------------------------------------

    def reward_terms(
        self,
        min_clearance_m: np.ndarray,
        n_collisions: np.ndarray,
        error_m: np.ndarray,
        tension_min_n: np.ndarray,
        mast_motion: np.ndarray,
    ) -> dict[str, np.ndarray]:
        """Every reward term but ``failure`` (added by :meth:`reward`), each (...)."""
        return {
            "clearance": rewards.clearance(min_clearance_m, self.safe_clearance_m),
            "collision": rewards.collision(n_collisions),
            "tracking": rewards.tracking(error_m, ERR_SCALE_M),
            "tension_margin": rewards.tension_margin(tension_min_n, self.tension_safe_n),
            "mast_effort": rewards.mast_effort(mast_motion, self.effort_scale),
        }

    def terminated(
        self,
        overload: np.ndarray,
        slack_run: np.ndarray,
        error_m: np.ndarray,
        n_collisions: np.ndarray,
    ) -> np.ndarray:
        """Overload, lasting slack, a lost track, or (``terminate_on_collision``) a collision."""
        failed = episode.failed(
            overload, slack_run, self.max_slack_steps, error_m, self.max_error_m
        )
        return failed | (self.terminate_on_collision & (np.asarray(n_collisions) > 0))

    @staticmethod
    def is_success(
        truncated: np.ndarray, collided: np.ndarray, slack_steps: np.ndarray
    ) -> np.ndarray:
        """The loop done with no collision and no slack step (...)."""
        return truncated & ~np.asarray(collided) & (np.asarray(slack_steps) == 0)
