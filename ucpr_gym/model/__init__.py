"""Pure numpy/scipy model of the UCPR: kinematics, dynamics, statics, workspace and the fields
of its physical state (no pybullet)."""
