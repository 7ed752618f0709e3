"""Re-export of :mod:`ucpr_gym.training.common` for scripts written against ``agents.common``."""

from ucpr_gym.training.common import *  # noqa: F403
from ucpr_gym.training.common import __all__  # noqa: F401
