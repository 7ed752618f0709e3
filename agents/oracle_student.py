"""``python -m agents.oracle_student`` in a repository checkout: the same command as ``ucpr
oracle-student``.

The command lives in
:mod:`ucpr_gym.cli.oracle_student`, the library it runs in
:mod:`ucpr_gym.training.oracle.student`
(both install with the package); the library's names are re-exported here for scripts.
"""

import sys

from ucpr_gym.cli.oracle_student import *  # noqa: F403
from ucpr_gym.cli.oracle_student import __all__, main  # noqa: F401
from ucpr_gym.training.oracle.student import *  # noqa: F403 - the library, re-exported for scripts and tests

if __name__ == "__main__":
    sys.exit(main(prog="python -m agents.oracle_student"))
