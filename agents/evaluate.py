"""``python -m agents.evaluate`` in a repository checkout: the same command as ``ucpr evaluate``.

The command lives in
:mod:`ucpr_gym.cli.evaluate`, the library it runs in
:mod:`ucpr_gym.training.evaluate.models`
(both install with the package); the library's names are re-exported here for scripts.
"""

import sys

from ucpr_gym.cli.evaluate import *  # noqa: F403
from ucpr_gym.cli.evaluate import __all__, main  # noqa: F401
from ucpr_gym.training.evaluate.models import *  # noqa: F403 - the library, re-exported for scripts and tests

if __name__ == "__main__":
    sys.exit(main(prog="python -m agents.evaluate"))
