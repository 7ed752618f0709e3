"""Durable output folders: built under a hidden name, flushed to disk, then published by a rename.

Every folder of outputs that the package writes (a training run folder, an evaluation's
``--out``) is built in a staging folder ``.ucpr-partial-<pid>-*`` (:data:`TMP_PREFIX`) beside
its final name, so that a failed or interrupted run never leaves a half-written output under
that name. :func:`publish_dir` then

1. fsyncs every file and folder of the staging folder (:func:`fsync_tree`), so that what the
   rename publishes is on disk, not only in the page cache, when a power loss follows;
2. moves it to its final name: a rename if the name is new or an empty folder; an existing
   folder is swapped with it in one atomic ``renameat2(RENAME_EXCHANGE)`` where the kernel and
   file system offer it, else moved aside to a hidden name first (between the two renames the
   old folder exists only under that hidden name); the old folder is then removed;
3. fsyncs the parent folder, so that the rename itself survives a power loss.

A kill that skips the clean-up (SIGKILL, OOM) leaves only a hidden staging folder, which
:func:`clean_stale_partials` removes once its process is gone.
"""

from __future__ import annotations

import contextlib
import ctypes
import errno
import os
import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path

__all__ = [
    "TMP_PREFIX",
    "clean_stale_partials",
    "fsync_path",
    "fsync_tree",
    "naming_file",
    "publish_dir",
    "replace_file",
    "staging_dir",
    "umask",
]

TMP_PREFIX = ".ucpr-partial-"
_RENAME_EXCHANGE = 2  # linux/fs.h
_AT_FDCWD = -100


def umask() -> int:
    """The process's file-mode creation mask (read without changing it for good)."""
    mask = os.umask(0)
    os.umask(mask)
    return mask


def fsync_path(path: str | Path) -> None:
    """Flush ``path`` (a regular file or a folder) to disk (``fsync``)."""
    flags = os.O_RDONLY | (getattr(os, "O_DIRECTORY", 0) if os.path.isdir(path) else 0)
    fd = os.open(path, flags)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def fsync_tree(root: str | Path) -> None:
    """fsync every regular file and folder under ``root`` (files before their folder, the
    deepest folders first, ``root`` last); symlinks are not followed."""
    for folder, _, files in os.walk(root, topdown=False):
        for name in files:
            path = os.path.join(folder, name)
            if os.path.isfile(path) and not os.path.islink(path):
                fsync_path(path)
        fsync_path(folder)


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OverflowError, ValueError):
        return True  # someone else's process (or not a pid we can judge): keep its files
    return True


def clean_stale_partials(directory: str | Path) -> None:
    """Remove ``.ucpr-partial-<pid>-*`` entries of ``directory`` whose process no longer exists."""
    try:
        entries = list(os.scandir(directory))
    except OSError:
        return
    for entry in entries:
        if not entry.name.startswith(TMP_PREFIX):
            continue
        pid_text = entry.name[len(TMP_PREFIX) :].split("-", 1)[0]
        if pid_text.isdigit() and not _pid_alive(int(pid_text)):
            shutil.rmtree(entry.path, ignore_errors=True)


def staging_dir(parent: str | Path) -> Path:
    """A new empty hidden folder ``parent/.ucpr-partial-<pid>-*`` (stale ones of dead processes
    in ``parent`` are removed first); raises OSError if ``parent`` cannot hold one."""
    clean_stale_partials(parent)
    return Path(tempfile.mkdtemp(prefix=f"{TMP_PREFIX}{os.getpid()}-", dir=parent))


def _exchange(a: Path, b: Path) -> bool:
    """Swap ``a`` and ``b`` atomically; False where the system cannot (no renameat2)."""
    try:
        renameat2 = ctypes.CDLL(None, use_errno=True).renameat2
    except (AttributeError, OSError):
        return False
    res = renameat2(_AT_FDCWD, os.fsencode(a), _AT_FDCWD, os.fsencode(b), _RENAME_EXCHANGE)
    if res == 0:
        return True
    err = ctypes.get_errno()
    if err in (errno.EINVAL, errno.ENOSYS, errno.ENOTSUP, errno.EOPNOTSUPP):
        return False
    raise OSError(err, os.strerror(err), str(b))


def publish_dir(staged: str | Path, dest: str | Path) -> Path:
    """Move the folder ``staged`` to ``dest`` durably (module docstring); returns ``dest``.

    ``dest`` must be on the same file system as ``staged`` (a sibling). An existing ``dest``
    that is a folder is replaced whole (its old content removed); any other existing ``dest``
    raises OSError and nothing moves.
    """
    staged, dest = Path(staged), Path(dest)
    fsync_tree(staged)
    old = None
    if dest.is_dir() and not dest.is_symlink() and os.listdir(dest):
        if _exchange(staged, dest):
            old = staged  # the swap left the old folder under the staging name
        else:
            old = Path(tempfile.mkdtemp(prefix=f"{TMP_PREFIX}{os.getpid()}-", dir=dest.parent))
            os.replace(dest, old)  # over the empty hidden folder
            os.replace(staged, dest)
    else:
        os.replace(staged, dest)  # a new name, or over an empty folder
    with contextlib.suppress(OSError):  # a parent we cannot open (no read bit): best effort
        fsync_path(dest.parent)
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)
    return dest


def replace_file(dest: str | Path, text: str) -> Path:
    """Write ``text`` (UTF-8) to the file ``dest`` durably: into a hidden ``.ucpr-partial-*``
    file beside it, fsynced, renamed over ``dest`` (an existing file keeps its mode), then the
    folder fsynced. A failure leaves ``dest`` as it was and no temporary file behind."""
    dest = Path(os.path.realpath(dest))  # a symlink stays a link to the replaced file
    mode = dest.stat().st_mode & 0o7777 if dest.is_file() else 0o666 & ~umask()
    fd, tmp = tempfile.mkstemp(prefix=f"{TMP_PREFIX}{os.getpid()}-", dir=dest.parent)
    try:
        with naming_file(dest), os.fdopen(fd, "w", encoding="utf-8", newline="") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
        os.chmod(tmp, mode)
        os.replace(tmp, dest)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise
    with contextlib.suppress(OSError):  # a parent we cannot open (no read bit): best effort
        fsync_path(dest.parent)
    return dest


@contextlib.contextmanager
def naming_file(path: str | Path) -> Iterator[None]:
    """Within the block, an OSError that names no file (a full disk or a file-size limit in
    ``write``) is re-raised naming ``path``, the file being written."""
    try:
        yield
    except OSError as exc:
        if exc.filename is not None:
            raise
        raise OSError(exc.errno, exc.strerror or str(exc), str(path)) from exc
