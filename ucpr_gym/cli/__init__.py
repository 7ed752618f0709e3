"""The ``ucpr`` command: ``ucpr plan`` and ``ucpr simulate`` (subcommands in COMMANDS)."""

from __future__ import annotations

import importlib
import sys
from collections.abc import Sequence

from ucpr_gym import __version__
from ucpr_gym.cli.common import ErrorParser, run_guarded

__all__ = ["COMMANDS", "main"]

# subcommand name -> module in ucpr_gym.cli exposing add_parser(subparsers) and run(args)
COMMANDS = {"plan": "plan", "simulate": "simulate"}


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``ucpr`` console script; returns the exit code."""
    parser = ErrorParser(prog="ucpr", description="Under-constrained cable robot tools.")
    parser.add_argument("--version", action="version", version=f"ucpr_gym {__version__}")
    sub = parser.add_subparsers(
        dest="command", required=True, metavar="COMMAND", parser_class=ErrorParser
    )
    modules = {}
    for name, module in COMMANDS.items():
        modules[name] = importlib.import_module(f"ucpr_gym.cli.{module}")
        modules[name].add_parser(sub)
    args = parser.parse_args(argv)
    return run_guarded(lambda: modules[args.command].run(args), f"ucpr {args.command}")


if __name__ == "__main__":
    sys.exit(main())
