"""Control laws in pure numpy (no pybullet): one vectorised home for each law.

- :mod:`~ucpr_gym.laws.cable`: the cable law and the pre-stretch of a rest length.
- :mod:`~ucpr_gym.laws.winch`: the winch (first-order lag, rate and acceleration limits).
- :mod:`~ucpr_gym.laws.setpoints`: the mast set-point law.
- :mod:`~ucpr_gym.laws.mast_limits`: the mast limits from the robot and actuator settings.

Each function broadcasts over any leading batch shape; the simulator's unrolled per-substep
loop copies the laws in plain floats and is tested equal to these (docs/design.md §2).
"""

from ucpr_gym.laws.cable import (
    cable_length_rate_m_s,
    cable_tension_n,
    prestretched_rest_length_m,
    prestretched_rest_length_rate_m_s,
    stretched_length_m,
)
from ucpr_gym.laws.mast_limits import MastLimits
from ucpr_gym.laws.setpoints import setpoint_step
from ucpr_gym.laws.winch import winch_step

__all__ = [
    "MastLimits",
    "cable_length_rate_m_s",
    "cable_tension_n",
    "prestretched_rest_length_m",
    "prestretched_rest_length_rate_m_s",
    "setpoint_step",
    "stretched_length_m",
    "winch_step",
]
