"""Joint indices of the UCPR multibody (see :mod:`ucpr_gym.sim.multibody`)."""

from __future__ import annotations

__all__ = ["EE_JOINTS", "MAST_ANGLE_JOINTS", "MAST_HEIGHT_JOINTS", "MAST_JOINTS", "NJ"]

NJ = 9
EE_JOINTS = (0, 1, 2)
MAST_ANGLE_JOINTS = (3, 5, 7)
MAST_HEIGHT_JOINTS = (4, 6, 8)
MAST_JOINTS = (*MAST_ANGLE_JOINTS, *MAST_HEIGHT_JOINTS)  # set-point order: θ1..3, H1..3
