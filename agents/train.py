"""``python -m agents.train`` in a repository checkout: the same command as ``ucpr train``.

The implementation lives in :mod:`ucpr_gym.training.sb3.train` (it installs with the package).
"""

import sys

from ucpr_gym.training.sb3.train import *  # noqa: F403 - re-exported for scripts and tests
from ucpr_gym.training.sb3.train import __all__, main  # noqa: F401

if __name__ == "__main__":
    sys.exit(main(prog="python -m agents.train"))
