"""Pure numpy/scipy model of the UCPR: kinematics, dynamics, workspace (no pybullet)."""
