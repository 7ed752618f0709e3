"""Re-export of :mod:`ucpr_gym.figures.evaluation` for scripts written against ``agents.plots``."""

from ucpr_gym.figures.evaluation import *  # noqa: F403
from ucpr_gym.figures.evaluation import __all__  # noqa: F401
