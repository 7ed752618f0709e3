"""``UCPR-Masts-v1``'s observation over a leading batch axis: what a decision needs.

v0's groups without ``prev_action`` (a closed loop through the previous action invites
copycat cloning), plus two groups about the targets the masts are heading to, over the
decision horizon (``horizon_steps`` reference samples ahead, the next decision):

- ``target_clearance`` (3): per cable, the smallest cable-obstacle clearance along the
  reference over the horizon with the masts at the current targets / 0.1 m (≤ 10);
- ``target_tension_margin`` (3): per cable, the smallest static tension (3×3 solve with the
  reference's acceleration) over the horizon at those targets, minus T_min, / (m_e g).

:meth:`MastsV1Task.decision_features` computes both (batched like every task function)::

    task.decision_features(robot, obstacles, p_ahead_m (..., n, 3), a_ahead_m_s2 (..., n, 3),
                           targets (..., 6))  -> (clearance (..., 3), tension margin (..., 3))
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, fields
from functools import cached_property

import numpy as np

from ucpr_gym.envs.layout import CABLES, ObservationLayout
from ucpr_gym.envs.masts.task_v0 import CLEARANCE_SCALE_M, OBS_CLIP, MastsTask, masts_layout
from ucpr_gym.geometry import Obstacle
from ucpr_gym.masts.clearance import segment_clearance
from ucpr_gym.masts.mast_model import pulleys
from ucpr_gym.model.dynamics import solve_tensions
from ucpr_gym.model.kinematics import attachment_offsets, make_q
from ucpr_gym.params import RobotParams

#: The observation reads ``min(clearance / CLEARANCE_SCALE_M, OBS_CLIP)``: a clearance capped
#: at this (a hair above OBS_CLIP × CLEARANCE_SCALE_M, so that the capped value divided by the
#: scale is still ≥ OBS_CLIP) gives the same observation, and the capped search skips the
#: segments whose bound is already past it (compiled where numba is installed).
OBS_CLEARANCE_CAP_M = OBS_CLIP * CLEARANCE_SCALE_M * (1.0 + 1e-9)

__all__ = ["MastsV1Task", "masts_v1_layout"]

_DROPPED = ("prev_action",)


def masts_v1_layout(
    lookahead_s: tuple[float, ...],
    max_obstacles: int,
    previous_action: bool = False,
    omit: tuple[str, ...] = (),
) -> ObservationLayout:
    """v0's layout without ``prev_action`` (kept, in v0's place, with ``previous_action``),
    plus ``target_clearance`` and ``target_tension_margin`` (before ``phase``), without the
    groups named in ``omit`` (the ablations; ``ValueError`` naming an unknown group)."""
    v0 = masts_layout(lookahead_s, max_obstacles)
    dropped = () if previous_action else _DROPPED
    groups = [(g, v0.names[sl]) for g, sl in v0.slices.items() if g not in dropped and g != "phase"]
    groups += [
        ObservationLayout.triple("target_clearance", CABLES),
        ObservationLayout.triple("target_tension_margin", CABLES),
        ("phase", v0.names[v0.slices["phase"]]),
    ]
    known = [g for g, _ in groups]
    unknown = [g for g in omit if g not in known]
    if unknown or len(set(omit)) == len(known):
        raise ValueError(
            f"omit_observation: {unknown[0]!r} is not a group of the observation "
            f"({', '.join(known)})"
            if unknown
            else "omit_observation: leaves no observation entry"
        )
    return ObservationLayout([(g, names) for g, names in groups if g not in omit])


@dataclass(frozen=True, eq=False)
class MastsV1Task(MastsTask):
    """:class:`MastsTask` with the v1 observation (module docstring); ``previous_action``
    keeps v0's ``prev_action`` group (the ablation that measures what dropping it changes);
    ``omit`` leaves groups out (the ablations of the others)."""

    previous_action: bool = False
    omit: tuple[str, ...] = ()

    @cached_property
    def layout(self) -> ObservationLayout:
        return masts_v1_layout(
            self.lookahead_s, self.max_obstacles, self.previous_action, self.omit
        )

    @cached_property
    def _v0_layout(self) -> ObservationLayout:
        return masts_layout(self.lookahead_s, self.max_obstacles)

    @cached_property
    def _v0(self) -> MastsTask:
        return MastsTask(**{f.name: getattr(self, f.name) for f in fields(MastsTask)})

    def observation(self, *args: np.ndarray) -> np.ndarray:
        """v0's observation (its layout, arguments as :meth:`MastsTask.observation`); the
        input :meth:`observation_v1` rearranges."""
        return self._v0.observation(*args)

    def observation_v1(
        self,
        v0_observation: np.ndarray,
        target_clearance_m: np.ndarray | None,
        target_tension_margin_n: np.ndarray | None,
    ) -> np.ndarray:
        """The v1 observation (..., layout.size) float32 from v0's and the decision features
        (either may be None when the layout omits its group)."""
        v0, lay = self._v0_layout, self.layout
        obs = np.empty((*np.shape(v0_observation)[:-1], lay.size))
        for g, sl in lay.slices.items():
            if g in v0.slices:
                obs[..., sl] = v0_observation[..., v0.slices[g]]
        if "target_clearance" in lay.slices:
            obs[..., lay.slices["target_clearance"]] = np.minimum(
                target_clearance_m / CLEARANCE_SCALE_M, OBS_CLIP
            )
        if "target_tension_margin" in lay.slices:
            obs[..., lay.slices["target_tension_margin"]] = target_tension_margin_n / self.weight_n
        return np.clip(obs, -OBS_CLIP, OBS_CLIP).astype(np.float32)

    @staticmethod
    def decision_features(
        robot: RobotParams,
        obstacles: Sequence[Obstacle],
        p_ahead_m: np.ndarray,
        a_ahead_m_s2: np.ndarray,
        targets: np.ndarray,
        cap_m: float | None = None,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Per cable (..., 3): min clearance and min static tension − T_min over the
        horizon samples (..., n, 3) with the masts at ``targets`` (..., 6); with ``cap_m``
        the clearance is ``min(clearance, cap_m)`` (the observation passes
        :data:`OBS_CLEARANCE_CAP_M`): :meth:`target_clearance` and
        :meth:`target_tension_margin`."""
        return (
            MastsV1Task.target_clearance(robot, obstacles, p_ahead_m, targets, cap_m),
            MastsV1Task.target_tension_margin(robot, p_ahead_m, a_ahead_m_s2, targets),
        )

    @staticmethod
    def target_clearance(
        robot: RobotParams,
        obstacles: Sequence[Obstacle],
        p_ahead_m: np.ndarray,
        targets: np.ndarray,
        cap_m: float | None = None,
    ) -> np.ndarray:
        """Per cable (..., 3): the min clearance to ``obstacles`` over the horizon samples
        (..., n, 3) with the masts at ``targets`` (..., 6) (inf without obstacles), capped at
        ``cap_m``."""
        if not obstacles:
            return np.full((*np.shape(p_ahead_m)[:-2], 3), np.inf)
        t = np.asarray(targets, dtype=float)[..., None, :]
        t = np.broadcast_to(t, (*np.shape(p_ahead_m)[:-1], 6))
        b = p_ahead_m[..., None, :] + attachment_offsets(robot)  # (..., n, 3 cables, 3)
        clear = segment_clearance(b, pulleys(robot, t), obstacles, 16, cap_m=cap_m)
        return clear.min(-1).min(-2)

    @staticmethod
    def target_tension_margin(
        robot: RobotParams, p_ahead_m: np.ndarray, a_ahead_m_s2: np.ndarray, targets: np.ndarray
    ) -> np.ndarray:
        """Per cable (..., 3): the min static tension − T_min over the horizon samples
        (..., n, 3) (3×3 solve with the accelerations ``a_ahead_m_s2``) with the masts at
        ``targets`` (..., 6)."""
        t = np.asarray(targets, dtype=float)[..., None, :]
        t = np.broadcast_to(t, (*np.shape(p_ahead_m)[:-1], 6))
        q = make_q(p_ahead_m, t[..., :3], t[..., 3:])
        qdd = np.zeros_like(q)
        qdd[..., :3] = a_ahead_m_s2
        tension = solve_tensions(robot, q, qdd).min(-2)
        return tension - robot.cable.tension_min_n
