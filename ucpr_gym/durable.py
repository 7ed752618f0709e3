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

:func:`replace_file` writes one file the same way, through a hidden
``.ucpr-partial-<pid>-<name>.*`` file beside it. A kill mid-write leaves that file; the next
:func:`replace_file` of the same destination removes it when it is stale
(:func:`clean_stale_partial_files`): its writer's pid is not a live process here **and** it has
not changed for :data:`STALE_PARTIAL_AGE_S`. Both, because each alone can hit a live writer: a
pid is only judged within this host's pid namespace (a writer in another container or on
another NFS client looks dead), and a live writer may be stopped or slow. A writer's file is
written right after it is created, so a live one is young; and if a removal ever did hit a live
writer, that writer's rename fails and reports it (its destination is never half-written).
"""

from __future__ import annotations

import contextlib
import ctypes
import errno
import os
import shutil
import stat
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path

__all__ = [
    "TMP_PREFIX",
    "STALE_PARTIAL_AGE_S",
    "clean_stale_partial_files",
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
#: Seconds without change after which a partial file of a dead writer is stale (an hour: far
#: longer than writing and fsyncing any text file :func:`replace_file` writes).
STALE_PARTIAL_AGE_S = 3600.0
#: How much of the destination's name a partial file of :func:`replace_file` carries.
_NAME_CHARS = 64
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


def _partial_file_stem(dest: Path) -> str:
    return f"{dest.name[:_NAME_CHARS]}."


def clean_stale_partial_files(dest: str | Path, now_s: float | None = None) -> list[Path]:
    """Remove the stale partial files :func:`replace_file` left for ``dest`` (module
    docstring): regular files ``.ucpr-partial-<pid>-<name>.*`` beside it whose ``pid`` is no
    live process and that have not changed for :data:`STALE_PARTIAL_AGE_S` before ``now_s``
    (default: now). Folders (staging folders) and other files are left alone. Returns the
    removed paths."""
    dest = Path(dest)
    now_s = time.time() if now_s is None else now_s
    stem, removed = _partial_file_stem(dest), []
    try:
        entries = list(os.scandir(dest.parent))
    except OSError:
        return removed
    for entry in entries:
        pid_text, _, rest = entry.name.removeprefix(TMP_PREFIX).partition("-")
        ours = entry.name.startswith(TMP_PREFIX) and pid_text.isdigit()
        if not (ours and rest.startswith(stem)):
            continue
        try:
            info = entry.stat(follow_symlinks=False)
        except OSError:
            continue
        old = now_s - info.st_mtime > STALE_PARTIAL_AGE_S
        if stat.S_ISREG(info.st_mode) and old and not _pid_alive(int(pid_text)):
            with contextlib.suppress(OSError):
                os.unlink(entry.path)
                removed.append(Path(entry.path))
    return removed


def replace_file(dest: str | Path, text: str) -> Path:
    """Write ``text`` (UTF-8) to the file ``dest`` durably: into a hidden
    ``.ucpr-partial-<pid>-<name>.*`` file beside it, fsynced, renamed over ``dest`` (an
    existing file keeps its mode), then the folder fsynced. A failure leaves ``dest`` as it was
    and no temporary file behind; the stale partial files a killed earlier write of ``dest``
    left are removed first (:func:`clean_stale_partial_files`)."""
    dest = Path(os.path.realpath(dest))  # a symlink stays a link to the replaced file
    mode = dest.stat().st_mode & 0o7777 if dest.is_file() else 0o666 & ~umask()
    clean_stale_partial_files(dest)
    prefix = f"{TMP_PREFIX}{os.getpid()}-{_partial_file_stem(dest)}"
    fd, tmp = tempfile.mkstemp(prefix=prefix, dir=dest.parent)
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
