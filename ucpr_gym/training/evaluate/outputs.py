"""Where ``ucpr evaluate`` writes: a staging folder beside ``--out``, published whole at the end.

Every output of one evaluation (CSV, Markdown, figures, videos) is written into a hidden
staging folder in ``--out``'s parent and, once all of them are written, moved to ``--out`` by
:func:`ucpr_gym.durable.publish_dir` (fsynced, then renamed; an earlier evaluation's folder is
replaced whole). A failure (a full disk, a file-size limit, an interrupt) therefore leaves
``--out`` exactly as it was: never one file cut short, never new files beside old ones.

Because the whole folder is replaced, ``--out`` must be a new name, an empty folder, or an
earlier evaluation's folder: one whose :data:`MANIFEST` lists every entry in it, or (written
before the manifest) one with a ``results.md`` and only files named ``*.csv``, ``*.md``,
``*.png`` or ``*.mp4``. Any other folder is refused before any work, naming what is in it.
"""

from __future__ import annotations

import contextlib
import errno
import os
import shutil
from collections.abc import Iterator
from pathlib import Path

from ucpr_gym.durable import TMP_PREFIX, publish_dir, staging_dir, umask
from ucpr_gym.errors import CliError

__all__ = ["MANIFEST", "OUTPUT_SUFFIXES", "check_out", "staged_output"]

#: The file of a published evaluation folder listing the files the evaluation wrote.
MANIFEST = ".ucpr-evaluation"
#: The kinds of file ``ucpr evaluate`` writes (how an evaluation folder without manifest looks).
OUTPUT_SUFFIXES = (".csv", ".md", ".png", ".mp4")
_MANIFEST_BYTES = 64 * 1024


def _listed(folder: Path) -> set[str] | None:
    """The names ``folder``'s manifest lists (None without a readable manifest)."""
    try:
        with open(folder / MANIFEST, "rb") as fh:
            raw = fh.read(_MANIFEST_BYTES + 1)
    except OSError:
        return None
    if len(raw) > _MANIFEST_BYTES:
        return None
    return set(raw.decode("utf-8", errors="replace").splitlines())


def _symlink_loop(path: Path) -> Path | None:
    """The first of ``path`` and its parents that is a symlink loop (None if there is none)."""
    for p in (path, *path.parents):
        if p.is_symlink():
            try:
                p.stat()
            except OSError as exc:
                if exc.errno == errno.ELOOP:
                    return p
    return None


def check_out(out: Path) -> None:
    """Raise CliError unless publishing into ``out`` destroys nothing but an earlier
    evaluation (module docstring), or if ``out`` or a parent is a symlink loop."""
    loop = _symlink_loop(Path(os.path.abspath(out)))
    if loop is not None:
        raise CliError(f"--out {out}: {loop} is a symlink loop (it resolves to itself)")
    out = Path(os.path.realpath(out))
    if not out.is_dir():
        return
    try:
        names = sorted(n for n in os.listdir(out) if not n.startswith(TMP_PREFIX))
    except OSError as exc:
        raise CliError(f"--out {out}: cannot read the folder ({exc.strerror})") from None
    if not names:
        return
    listed = _listed(out)
    if listed is not None:
        foreign = [n for n in names if n != MANIFEST and n not in listed]
    else:
        foreign = [
            n
            for n in names
            if not (n.endswith(OUTPUT_SUFFIXES) and (out / n).is_file()) or (out / n).is_symlink()
        ]
        if "results.md" not in names:
            foreign = foreign or names
    if foreign:
        shown = ", ".join(foreign[:5]) + (", …" if len(foreign) > 5 else "")
        raise CliError(
            f"--out {out}: the folder holds files that are not an evaluation's ({shown}); "
            "ucpr evaluate replaces the whole folder: give a new or empty folder, or an "
            "earlier evaluation's"
        )


def _culprit(exc: OSError, staged: Path, out: Path) -> str:
    """The output file an OSError was raised for (as it will be named in ``out``); the
    writers name it (:func:`ucpr_gym.durable.naming_file`), else ``out`` itself."""
    if not exc.filename:
        return str(out)
    name = Path(os.fsdecode(exc.filename))
    with contextlib.suppress(ValueError):
        return str(out / name.relative_to(staged))
    return str(name)


@contextlib.contextmanager
def staged_output(out: Path) -> Iterator[Path]:
    """Yield the staging folder to write every output of ``out`` into; publish it as ``out``
    if the block succeeds, else remove it (``out`` unchanged).

    Raises:
        CliError: ``out`` may not be replaced (:func:`check_out`), or writing failed (an
            OSError: the message names the file and says that ``out`` was left as it was).
    """
    check_out(out)
    real = Path(os.path.realpath(out))  # a symlink to a folder stays a link
    try:
        real.parent.mkdir(parents=True, exist_ok=True)
        staged = staging_dir(real.parent)
        mode = real.stat().st_mode & 0o7777 if real.is_dir() else 0o777 & ~umask()
        os.chmod(staged, mode)  # the published folder keeps the mode of the one it replaces
    except OSError as exc:
        raise CliError(f"--out {out}: cannot write in {real.parent} ({exc.strerror})") from None
    try:
        try:
            yield staged
            names = sorted(str(p.relative_to(staged)) for p in staged.iterdir())
            (staged / MANIFEST).write_text("".join(f"{n}\n" for n in names), encoding="utf-8")
            publish_dir(staged, real)
        except OSError as exc:
            raise CliError(
                f"--out {out}: cannot write {_culprit(exc, staged, out)} "
                f"({exc.strerror or exc}); nothing was published, {out} is as it was"
            ) from None
    finally:
        shutil.rmtree(staged, ignore_errors=True)
