"""The user-facing error the library raises for bad input (an option, a file, a missing extra).

:class:`CliError` is a user error: the command line (:func:`ucpr_gym.cli.command.run_guarded`)
prints it as one line on stderr with exit code 2. Configuration-file errors are
:class:`ucpr_gym.config_io.ConfigError` (a ValueError), which the command line treats alike.
"""

from __future__ import annotations

__all__ = ["CliError"]


class CliError(Exception):
    """A user error: printed as one line on stderr, exit code 2."""
