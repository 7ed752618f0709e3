"""The limits of the mast set-points, built in one place from the robot and actuator settings."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ucpr_gym.params import RobotParams
from ucpr_gym.settings import ActuatorParams

__all__ = ["MastLimits"]


@dataclass(frozen=True)
class MastLimits:
    """Travel, rate and acceleration limits of the mast set-points.

    Each attribute is a (6,) array in the order θ1..3 (rad), H1..3 (m); travel limits are
    offsets from nominal.

    Attributes:
        low, high: travel limits.
        rate: rate limits (rad/s, m/s).
        accel: acceleration limits of the set-points (rad/s², m/s²).
    """

    low: np.ndarray
    high: np.ndarray
    rate: np.ndarray
    accel: np.ndarray

    @classmethod
    def from_params(cls, robot: RobotParams, actuators: ActuatorParams | None = None) -> MastLimits:
        """The limits of ``robot``'s masts with ``actuators``' set-point accelerations
        (default ``ActuatorParams()``)."""
        m, a = robot.mast, ActuatorParams() if actuators is None else actuators
        return cls(
            low=np.array([m.angle_travel_rad[0]] * 3 + [m.height_travel_m[0]] * 3, dtype=float),
            high=np.array([m.angle_travel_rad[1]] * 3 + [m.height_travel_m[1]] * 3, dtype=float),
            rate=np.array([m.angle_rate_max_rad_s] * 3 + [m.height_rate_max_m_s] * 3, dtype=float),
            accel=np.array(
                [a.mast_angle_accel_max_rad_s2] * 3 + [a.mast_height_accel_max_m_s2] * 3,
                dtype=float,
            ),
        )
