"""``python -m agents.tune`` in a repository checkout: the same command as ``ucpr tune``.

The implementation lives in :mod:`ucpr_gym.training.tune.study` (it installs with the package).
"""

import sys

from ucpr_gym.training.tune.study import *  # noqa: F403 - re-exported for scripts and tests
from ucpr_gym.training.tune.study import __all__, main  # noqa: F401

if __name__ == "__main__":
    sys.exit(main(prog="python -m agents.tune"))
