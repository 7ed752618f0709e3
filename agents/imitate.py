"""``python -m agents.imitate`` in a repository checkout: the same command as ``ucpr imitate``.

The implementation lives in :mod:`ucpr_gym.training.imitation.imitate` (it installs with the
package).
"""

import sys

from ucpr_gym.training.imitation.imitate import *  # noqa: F403 - re-exported for scripts and tests
from ucpr_gym.training.imitation.imitate import __all__, main  # noqa: F401

if __name__ == "__main__":
    sys.exit(main(prog="python -m agents.imitate"))
