"""Trajectory planning: 1-D profiles, line/arc paths, sampled references (pure numpy)."""
