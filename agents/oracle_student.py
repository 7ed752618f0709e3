"""``python -m agents.oracle_student`` in a repository checkout: distil the privileged oracle
into a frame-stacked residual on a cascade (UCPR-v0).

The implementation lives in :mod:`ucpr_gym.training.oracle.student` (it installs with the
package).
"""

import sys

from ucpr_gym.training.oracle.student import *  # noqa: F403 - re-exported for scripts and tests
from ucpr_gym.training.oracle.student import __all__, main  # noqa: F401

if __name__ == "__main__":
    sys.exit(main(prog="python -m agents.oracle_student"))
