"""``python -m agents.tune`` in a repository checkout: the same command as ``ucpr tune``.

The command lives in
:mod:`ucpr_gym.cli.tune`, the library it runs in
:mod:`ucpr_gym.training.tune.study`
(both install with the package); the library's names are re-exported here for scripts.
"""

import sys

from ucpr_gym.cli.tune import *  # noqa: F403
from ucpr_gym.cli.tune import __all__, main  # noqa: F401
from ucpr_gym.training.tune.study import *  # noqa: F403 - the library, re-exported for scripts and tests

if __name__ == "__main__":
    sys.exit(main(prog="python -m agents.tune"))
