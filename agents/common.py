"""Re-export of :mod:`ucpr_gym.training.factory` for scripts written against ``agents.common``."""

from ucpr_gym.training.factory import *  # noqa: F403
from ucpr_gym.training.factory import __all__  # noqa: F401
