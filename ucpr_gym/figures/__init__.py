"""Figures of simulation results (matplotlib, imported lazily by the CLI; no pybullet)."""
