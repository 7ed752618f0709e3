"""Re-export of :mod:`ucpr_gym.training.sb3.factory` and
:mod:`ucpr_gym.training.sb3.environments` for scripts written against ``agents.common``."""

from ucpr_gym.training.sb3 import environments, factory
from ucpr_gym.training.sb3.environments import *  # noqa: F403
from ucpr_gym.training.sb3.factory import *  # noqa: F403

__all__ = [*factory.__all__, *environments.__all__]
