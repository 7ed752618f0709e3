"""Shared CLI plumbing: argument types, one-line errors with exit code 2, atomic outputs."""

from __future__ import annotations

import argparse
import contextlib
import os
import sys
import tempfile
from collections.abc import Callable, Iterator
from pathlib import Path

from ucpr_gym.planning.reference import METHODS

__all__ = [
    "CliError",
    "ErrorParser",
    "add_reference_args",
    "atomic_output",
    "positive_float",
    "positive_int",
    "run_guarded",
]

EXIT_USAGE = 2


class CliError(Exception):
    """A user error: printed as one line on stderr, exit code 2."""


class ErrorParser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line on stderr and exit code 2."""

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(EXIT_USAGE, f"{self.prog}: error: {message}\n")


def positive_float(text: str) -> float:
    """argparse type: a finite number > 0."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number > 0, got {text!r}") from None
    if not value > 0 or value == float("inf"):
        raise argparse.ArgumentTypeError(f"expected a finite number > 0, got {text!r}")
    return value


def positive_int(text: str) -> int:
    """argparse type: an integer > 0."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer > 0, got {text!r}") from None
    if value <= 0:
        raise argparse.ArgumentTypeError(f"expected an integer > 0, got {text!r}")
    return value


def add_reference_args(
    parser: argparse.ArgumentParser,
    methods: tuple[str, ...] = METHODS,
    method_help: str = "planner applied per axis between knots, or the given path itself",
    speed_help: str = "time-scale factor: 2 runs the loop in half the time (default 1)",
) -> None:
    """The options every trajectory command shares (method, path, robot, dt, speed, units)."""
    parser.add_argument("--method", required=True, choices=methods, help=method_help)
    parser.add_argument(
        "--path",
        type=Path,
        default=None,
        help="path YAML (default: the paper loop, configs/paths/paper.yaml)",
    )
    parser.add_argument(
        "--robot", type=Path, default=None, help="robot YAML (default: configs/robot/paper.yaml)"
    )
    parser.add_argument(
        "--dt", type=positive_float, default=0.01, help="output sample period in s (default 0.01)"
    )
    parser.add_argument(
        "--speed",
        type=positive_float,
        default=1.0,
        help=speed_help,
    )
    parser.add_argument(
        "--units",
        choices=("m", "mm"),
        default="m",
        help="length unit of positions, velocities, accelerations, cable lengths",
    )


@contextlib.contextmanager
def atomic_output(path: Path) -> Iterator[Path]:
    """Yield a temporary path next to ``path``; it replaces ``path`` only if the block succeeds.

    An unwritable destination raises CliError before any work is written; on error nothing is
    left behind (no partial output file).
    """
    path = Path(path)
    parent = path.parent if str(path.parent) else Path(".")
    if path.is_dir():
        raise CliError(f"cannot write {path}: it is a directory")
    if not parent.is_dir():
        raise CliError(f"cannot write {path}: directory {parent} does not exist")
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=path.suffix, dir=parent)
    except OSError as exc:
        raise CliError(f"cannot write {path}: {exc.strerror}") from None
    os.close(fd)
    tmp_path = Path(tmp)
    umask = os.umask(0)
    os.umask(umask)
    try:
        yield tmp_path
        os.chmod(tmp_path, 0o666 & ~umask)  # mkstemp makes 0600; give the usual mode
        os.replace(tmp_path, path)
    finally:
        if tmp_path.exists():
            tmp_path.unlink()


def run_guarded(fn: Callable[[], int | None], prog: str) -> int:
    """Run a command body; user errors (CliError, ValueError) become one stderr line, exit 2."""
    try:
        return int(fn() or 0)
    except (CliError, ValueError) as exc:
        msg = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        print(f"{prog}: error: {msg}", file=sys.stderr)
        return EXIT_USAGE
