"""Re-export of :mod:`ucpr_gym.training.sb3.factory` for scripts written against
``agents.common``."""

from ucpr_gym.training.sb3.factory import *  # noqa: F403
from ucpr_gym.training.sb3.factory import __all__  # noqa: F401
