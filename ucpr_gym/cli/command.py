"""Shared CLI plumbing: argument types, one-line errors with exit code 2, safe outputs.

Exit codes live here; the error the library raises, :class:`~ucpr_gym.errors.CliError`, in
:mod:`ucpr_gym.errors` (re-exported here).

Outputs: :mod:`ucpr_gym.cli.outputs` (re-exported here).

:func:`run_guarded` turns user errors, I/O errors (full disk, ``ulimit -f``, permissions) and
``MemoryError`` into one line on stderr with exit code 2, SIGINT into exit code 130 and SIGTERM
into 143, each after the temporary files are removed.
"""

from __future__ import annotations

import argparse
import contextlib
import math
import signal
import sys
import threading
import warnings
from collections.abc import Callable, Iterator
from pathlib import Path

from ucpr_gym.cli.outputs import (
    TMP_PREFIX,
    add_force_arg,
    atomic_output,
    clean_stale_partials,
    writes_in_place,
)
from ucpr_gym.cli.outputs import guard_stdout as _guard_stdout
from ucpr_gym.config_io import NUMBER_MAGNITUDE, truncate
from ucpr_gym.errors import CliError, UcprDeprecationWarning
from ucpr_gym.planning.paths.reference import METHODS

__all__ = [
    "EXIT_INTERRUPTED",
    "EXIT_TERMINATED",
    "EXIT_USAGE",
    "TMP_PREFIX",
    "CliError",
    "DefaultsHelpFormatter",
    "ErrorParser",
    "add_force_arg",
    "add_reference_args",
    "atomic_output",
    "clean_stale_partials",
    "positive_float",
    "positive_int",
    "run_guarded",
    "writes_in_place",
]

EXIT_USAGE = 2
EXIT_INTERRUPTED = 130  # 128 + SIGINT
EXIT_TERMINATED = 143  # 128 + SIGTERM


class DefaultsHelpFormatter(argparse.HelpFormatter):
    """Appends ``(default: X)`` to an option's help unless the help names its default already
    (e.g. "default: the config's value") or there is none to show (None, False, [])."""

    def _get_help_string(self, action: argparse.Action) -> str:
        text = action.help or ""
        default = action.default
        if "default" in text or not action.option_strings or default is argparse.SUPPRESS:
            return text
        if default is None or default is False or default == []:
            return text
        return f"{text} (default: %(default)s)"


class ErrorParser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line on stderr and exit code 2; option help shows
    the defaults (:class:`DefaultsHelpFormatter`)."""

    def __init__(self, *args, **kwargs) -> None:
        kwargs.setdefault("formatter_class", DefaultsHelpFormatter)
        super().__init__(*args, **kwargs)

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(EXIT_USAGE, f"{self.prog}: error: {message}\n")


def positive_float(text: str) -> float:
    """argparse type: a finite number > 0 in the supported range [1e-12, 1e12]."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected a number > 0, got {truncate(text, 40)!r}"
        ) from None
    lo, hi = NUMBER_MAGNITUDE
    if not math.isfinite(value) or not lo <= value <= hi:
        raise argparse.ArgumentTypeError(
            f"expected a finite number in [{lo:g}, {hi:g}], got {truncate(text, 40)!r}"
        )
    return value


def positive_int(text: str) -> int:
    """argparse type: an integer > 0."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected an integer > 0, got {truncate(text, 40)!r}"
        ) from None
    if value <= 0:
        raise argparse.ArgumentTypeError(f"expected an integer > 0, got {truncate(text, 40)!r}")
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
        help="length unit of positions, velocities, accelerations, cable lengths (default m)",
    )


class _Terminated(BaseException):
    """SIGTERM, raised in the main thread so that ``finally`` blocks remove temporary files."""


def _raise_terminated(signum: int, frame: object) -> None:
    raise _Terminated


@contextlib.contextmanager
def _signals() -> Iterator[None]:
    """SIGTERM raises _Terminated; SIGXFSZ is ignored (``ulimit -f`` then raises EFBIG)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    saved = {}
    wanted = {signal.SIGTERM: _raise_terminated}
    if hasattr(signal, "SIGXFSZ"):
        wanted[signal.SIGXFSZ] = signal.SIG_IGN
    for sig, handler in wanted.items():
        if signal.getsignal(sig) == signal.SIG_DFL:  # never override the caller's own handler
            saved[sig] = signal.SIG_DFL
            signal.signal(sig, handler)
    try:
        yield
    finally:
        for sig, handler in saved.items():
            signal.signal(sig, handler)


def _one_line(exc: BaseException) -> str:
    text = str(exc)
    return truncate(text.splitlines()[0]) if text.strip() else type(exc).__name__


def run_guarded(fn: Callable[[], int | None], prog: str) -> int:
    """Run a command body; every failure of a start is one stderr line and an exit code.

    User errors (CliError, ValueError), I/O errors (OSError: full disk, ``ulimit -f``,
    permissions) and MemoryError give exit code 2, SIGINT 130, SIGTERM 143. Messages are cut
    to one line of at most 300 characters. The package's deprecation warnings are shown on
    stderr (once per place), not hidden as Python does outside ``__main__``.
    """
    try:
        with _guard_stdout(), _signals(), warnings.catch_warnings():
            # Python hides a DeprecationWarning raised outside __main__; a command's user is
            # the one who must see that a name or option they gave is deprecated.
            warnings.simplefilter("default", UcprDeprecationWarning)
            return int(fn() or 0)
    except (CliError, ValueError) as exc:
        msg = _one_line(exc)
    except OSError as exc:
        where = f"{exc.filename}: " if exc.filename else ""
        msg = truncate(f"{where}{exc.strerror or _one_line(exc)}")
    except MemoryError:
        msg = "out of memory"
    except KeyboardInterrupt:
        print(f"{prog}: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except _Terminated:
        print(f"{prog}: terminated", file=sys.stderr)
        return EXIT_TERMINATED
    print(f"{prog}: error: {msg}", file=sys.stderr)
    return EXIT_USAGE
