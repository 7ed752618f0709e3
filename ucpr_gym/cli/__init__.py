"""The ``ucpr`` command: ``ucpr plan``, ``simulate``, ``pretrained`` and ``compare`` (subcommands in
COMMANDS) and the training commands ``ucpr train|evaluate|imitate|demo|tune|oracle-student``
(TRAINING_COMMANDS, which need the ``train`` extra)."""

from __future__ import annotations

import importlib
import platform
import sys
from collections.abc import Sequence
from importlib import metadata

from ucpr_gym import __version__
from ucpr_gym.cli.command import ErrorParser, run_guarded

__all__ = ["COMMANDS", "TRAINING_COMMANDS", "build_parser", "main", "version_banner"]

# subcommand name -> module in ucpr_gym.cli exposing add_parser(subparsers) and run(args)
COMMANDS = {
    "plan": "plan",
    "simulate": "simulate",
    "pretrained": "pretrained",
    "compare": "compare",
}
# subcommand name -> module in ucpr_gym.cli exposing main(argv, prog) with its own parser
TRAINING_COMMANDS = {
    "train": "ucpr_gym.cli.train",
    "evaluate": "ucpr_gym.cli.evaluate",
    "imitate": "ucpr_gym.cli.imitate",
    "demo": "ucpr_gym.cli.demo",
    "tune": "ucpr_gym.cli.tune",
    "oracle-student": "ucpr_gym.cli.oracle_student",
}


def version_banner() -> str:
    """One line: this package's version, Python's and those of gymnasium and pybullet."""

    def version(dist: str) -> str:
        try:
            return metadata.version(dist)
        except metadata.PackageNotFoundError:
            return "not installed"

    return (
        f"ucpr_gym {__version__} (python {platform.python_version()}, "
        f"gymnasium {version('gymnasium')}, pybullet {version('pybullet')})"
    )


def build_parser() -> ErrorParser:
    """The ``ucpr`` parser with every subcommand (the training ones only for ``--help``)."""
    parser = ErrorParser(prog="ucpr", description="Under-constrained cable robot tools.")
    parser.add_argument(
        "--version",
        action="version",
        version=version_banner(),
        help="print the versions of ucpr_gym, Python, gymnasium and pybullet, and exit",
    )
    sub = parser.add_subparsers(
        dest="command", required=True, metavar="COMMAND", parser_class=ErrorParser
    )
    for module in COMMANDS.values():
        importlib.import_module(f"ucpr_gym.cli.{module}").add_parser(sub)
    for name, module in TRAINING_COMMANDS.items():  # parsed by their own main(), see main()
        doc = importlib.import_module(module).__doc__ or ""
        summary = doc.strip().splitlines()[0].rstrip(".")
        sub.add_parser(name, help=f"{summary[0].lower()}{summary[1:]} (train extra)")
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``ucpr`` console script; returns the exit code."""
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv and argv[0] in TRAINING_COMMANDS:  # these parse their own options
        module = importlib.import_module(TRAINING_COMMANDS[argv[0]])
        return module.main(argv[1:], prog=f"ucpr {argv[0]}")
    args = build_parser().parse_args(argv)
    module = importlib.import_module(f"ucpr_gym.cli.{COMMANDS[args.command]}")
    return run_guarded(lambda: module.run(args), f"ucpr {args.command}")


if __name__ == "__main__":
    sys.exit(main())
