"""ucpr_gym: a Gymnasium benchmark for an under-constrained cable-suspended parallel robot."""

__version__ = "0.1.0"
