"""``python -m ucpr_gym.cli`` is the ``ucpr`` command."""

import sys

from ucpr_gym.cli import main

sys.exit(main())
