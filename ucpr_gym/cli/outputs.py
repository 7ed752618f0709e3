"""Safe command outputs: what ``--out`` may name and how each kind is written.

:func:`atomic_output`, by what ``--out`` names:

- a regular file, or a new name: written to a temporary file in a hidden directory
  ``.ucpr-partial-<pid>-*`` beside it, flushed to disk (``fsync``), then moved over it with
  ``os.replace`` only if the whole write succeeded (the folder is fsynced after the rename).
  A replaced file keeps its mode (and, as root, its owner). A read-only file (no write bit,
  or not writable by the user) is refused unless ``force``. A kill that
  skips the clean-up (SIGKILL, OOM) leaves only that hidden directory, whose name matches no
  ``*.csv``/``*.png`` glob; the next run writing into the same directory removes it once its
  process is gone.
- a symlink: followed; the file it points to is replaced as above and the link stays a link.
- a character device (``/dev/null``, a terminal), a FIFO, ``/dev/stdout``, ``/dev/stderr``,
  ``/dev/fd/N`` or ``-`` (standard output): written directly, in place (no temporary file,
  so not atomic; the device or pipe is never replaced).
- a directory, a block device or a socket: refused.
"""

from __future__ import annotations

import argparse
import contextlib
import errno
import os
import shutil
import stat
import sys
from collections.abc import Iterator
from pathlib import Path

from ucpr_gym.durable import (
    TMP_PREFIX,
    clean_stale_partials,
    fsync_path,
    staging_dir,
    umask,
)
from ucpr_gym.errors import CliError

__all__ = [
    "TMP_PREFIX",
    "add_force_arg",
    "atomic_output",
    "clean_stale_partials",
    "guard_stdout",
    "writes_in_place",
]


def add_force_arg(parser: argparse.ArgumentParser) -> None:
    """``--force``: replace read-only output files (see :func:`atomic_output`)."""
    parser.add_argument(
        "--force",
        action="store_true",
        help="replace output files even if they are read-only (their mode is kept)",
    )


# Paths that name an already open stream of this process: written in place, never resolved.
_STREAM_NAMES = ("/dev/stdout", "/dev/stderr")
_STREAM_PREFIXES = ("/dev/fd/", "/proc/self/fd/")
_DISK_FULL = {errno.ENOSPC, errno.EFBIG, errno.EDQUOT, errno.EROFS}


def _is_stream_name(path: Path) -> bool:
    text = str(path)
    return text == "-" or text in _STREAM_NAMES or text.startswith(_STREAM_PREFIXES)


def writes_in_place(path: Path) -> bool:
    """True if :func:`atomic_output` writes ``path`` in place: standard output, ``/dev/fd/N``,
    a character device or a FIFO (symlinks followed). Such a destination has no directory of
    its own, so a command should write no sidecar files "next to" it."""
    path = Path(path)
    if _is_stream_name(path):
        return True
    try:
        mode = os.stat(os.path.realpath(path)).st_mode
    except OSError:
        return False
    return stat.S_ISCHR(mode) or stat.S_ISFIFO(mode)


_STDOUT_NAMES = ("-", "/dev/stdout", "/dev/fd/1", "/proc/self/fd/1")
_saved_stdout: list = []  # sys.stdout of each guard_stdout block in progress


@contextlib.contextmanager
def _direct_output(path: Path) -> Iterator[Path]:
    """A stream (device, FIFO, stdout): the caller writes to it in place.

    Within :func:`guard_stdout`, once data went to standard output the command's status lines
    (``print``) go to stderr, so that the data stays clean.
    """
    to_stdout = str(path) in _STDOUT_NAMES
    target = Path("/dev/stdout") if str(path) == "-" else path
    if to_stdout:
        sys.stdout.flush()
    try:
        yield target
    except OSError as exc:
        raise CliError(f"cannot write {path}: {exc.strerror or exc}") from None
    if to_stdout and _saved_stdout:
        sys.stdout = sys.stderr


@contextlib.contextmanager
def atomic_output(path: Path, force: bool = False) -> Iterator[Path]:
    """Yield the path to write ``path``'s new content to; see the module docstring per kind.

    For a regular file the yielded path is a temporary file that replaces ``path`` only if the
    block succeeds; on any error or interrupt it is removed and ``path`` is left unchanged. An
    unwritable destination raises CliError before any work is written.

    Args:
        path: the destination as the user gave it.
        force: replace a read-only regular file (keeping its mode).
    """
    path = Path(path)
    if _is_stream_name(path):
        with _direct_output(path) as target:
            yield target
        return
    real = Path(os.path.realpath(path))  # follows symlinks: the link itself stays
    try:
        st: os.stat_result | None = os.stat(real)
    except FileNotFoundError:
        st = None
    except OSError as exc:
        raise CliError(f"cannot write {path}: {exc.strerror}") from None
    if st is not None:
        mode = st.st_mode
        if stat.S_ISDIR(mode):
            raise CliError(f"cannot write {path}: it is a directory")
        if stat.S_ISBLK(mode) or stat.S_ISSOCK(mode):
            kind = "block device" if stat.S_ISBLK(mode) else "socket"
            raise CliError(f"cannot write {path}: it is a {kind}; refusing to write over it")
        if not stat.S_ISREG(mode):  # character device or FIFO: write in place
            with _direct_output(path) as target:
                yield target
            return
        if not force and not mode & 0o222:
            raise CliError(
                f"cannot write {path}: it is read-only (mode {stat.S_IMODE(mode):04o}); "
                "pass --force to replace it"
            )
        if not force and not os.access(real, os.W_OK):
            raise CliError(
                f"cannot write {path}: it is not writable by you (permission denied, or an "
                "immutable file); pass --force to try replacing it"
            )
    parent = real.parent
    if not parent.is_dir():
        raise CliError(f"cannot write {path}: directory {parent} does not exist")
    try:
        tmp_dir = staging_dir(parent)
    except OSError as exc:
        raise CliError(f"cannot write {path}: directory {parent}: {exc.strerror}") from None
    tmp_path = tmp_dir / real.name  # same name: the format can be inferred from the suffix
    try:
        try:
            tmp_path.touch()
            yield tmp_path
        except OSError as exc:
            if exc.errno in _DISK_FULL or exc.filename in (str(tmp_path), tmp_path):
                raise CliError(f"cannot write {path}: {exc.strerror or exc}") from None
            raise
        try:
            os.chmod(tmp_path, stat.S_IMODE(st.st_mode) if st else 0o666 & ~umask())
            if st is not None and os.geteuid() == 0:
                with contextlib.suppress(OSError):
                    os.chown(tmp_path, st.st_uid, st.st_gid)
            fsync_path(tmp_path)
            os.replace(tmp_path, real)
        except OSError as exc:
            hint = " (an immutable or protected file?)" if exc.errno == errno.EPERM else ""
            raise CliError(f"cannot write {path}: {exc.strerror}{hint}") from None
    finally:
        shutil.rmtree(tmp_dir, ignore_errors=True)
    with contextlib.suppress(OSError):  # the rename itself, on disk (best effort)
        fsync_path(parent)


@contextlib.contextmanager
def guard_stdout() -> Iterator[None]:
    """Within the block, once data went to standard output, ``print`` goes to stderr (so the
    data stays clean); ``sys.stdout`` is restored at the end."""
    _saved_stdout.append(sys.stdout)
    try:
        yield
    finally:
        sys.stdout = _saved_stdout.pop()
