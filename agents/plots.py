"""Re-export of :mod:`ucpr_gym.training.plots` for scripts written against ``agents.plots``."""

from ucpr_gym.training.plots import *  # noqa: F403
from ucpr_gym.training.plots import __all__  # noqa: F401
