"""The user-facing errors and warnings the library raises.

:class:`CliError` is a user error: the command line (:func:`ucpr_gym.cli.command.run_guarded`)
prints it as one line on stderr with exit code 2. Configuration-file errors are
:class:`ucpr_gym.config_io.ConfigError` (a ValueError), which the command line treats alike.
:class:`UcprDeprecationWarning` marks a name or option of this package that is deprecated; the
command line shows it on stderr.
"""

from __future__ import annotations

__all__ = ["CliError", "UcprDeprecationWarning"]


class CliError(Exception):
    """A user error: printed as one line on stderr, exit code 2."""


class UcprDeprecationWarning(DeprecationWarning):
    """A deprecated name or option of this package (a ``DeprecationWarning``, so the usual
    filters apply; the command line shows it, which Python does not outside ``__main__``)."""
