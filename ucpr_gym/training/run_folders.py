"""The run folders of the training commands (``ucpr train``, ``ucpr imitate``, ``ucpr
oracle-student``): ``root/<env_id>_<k>`` with the next free ``k`` (rl-zoo3's layout), built under
a hidden name and published whole.

A run is built in a hidden folder ``root/.<env_id>_*.partial`` (:class:`StagedRunDir`) and
renamed to its number only once every file of it is written (``ucpr train``: after the final
``model.zip``, the normalisation statistics and ``config.yml``), so that a run folder that
exists is complete: a failure or an interrupt before that removes the hidden folder (its
checkpoints with it) and burns no run number. An error about a file of the hidden folder names
that file under the run folder it was being written for (:meth:`StagedRunDir.discard_after`).
"""

from __future__ import annotations

import os
import shutil
import tempfile
import time
from pathlib import Path

from ucpr_gym.durable import publish_dir
from ucpr_gym.errors import CliError

__all__ = ["NOT_SAVED", "StagedRunDir", "next_free_run_dir", "next_run_dir"]

#: What an error naming a file of an unpublished run adds: no run folder was left behind.
NOT_SAVED = "the run was not saved"


def next_free_run_dir(root: Path, env_id: str) -> Path:
    """``root/<env_id>_<k>`` for the next free ``k`` (one more than the largest taken; not
    created)."""
    taken = [
        int(p.name.rsplit("_", 1)[1])
        for p in Path(root).glob(f"{env_id}_*")
        if p.name.rsplit("_", 1)[1].isdigit()
    ]
    return Path(root) / f"{env_id}_{max(taken, default=0) + 1}"


def next_run_dir(root: Path, env_id: str) -> Path:
    """Create and return ``root/<env_id>_<k>`` with the next free k (rl-zoo3 layout)."""
    root.mkdir(parents=True, exist_ok=True)
    run = next_free_run_dir(root, env_id)
    run.mkdir()
    return run


class StagedRunDir:
    """A run folder built under a hidden temporary name in ``root`` and published as
    ``root/<env_id>_<k>`` (the next free k) only once it is complete, so that a failed or
    interrupted run leaves no folder and burns no run number.

    ``path`` is the folder to build in; :meth:`publish` renames it and returns the final
    name; :meth:`discard` removes it and the folders of ``root`` it created. A ``root`` that
    exists but is not a directory raises :class:`CliError` (nothing created).
    """

    def __init__(self, root: Path, env_id: str, option: str = "-f/--log-folder"):
        root = Path(root)
        for parent in (root, *root.parents):
            if parent.exists() and not parent.is_dir():
                raise CliError(f"{option} {root}: {parent} is not a directory")
        self._created = [p for p in (root, *root.parents) if not p.exists()]
        root.mkdir(parents=True, exist_ok=True)
        self.root, self.env_id = root, env_id
        self.path = Path(tempfile.mkdtemp(prefix=f".{env_id}_", suffix=".partial", dir=root))
        self.published: Path | None = None
        #: ``time.perf_counter()`` when the folder was made (the start of its run's wall time).
        self.started_s = time.perf_counter()

    def publish(self) -> Path:
        """Rename the folder to ``root/<env_id>_<k>`` (atomic; the next free k), its files and
        the rename flushed to disk (:func:`ucpr_gym.durable.publish_dir`)."""
        while True:
            run = next_free_run_dir(self.root, self.env_id)
            try:
                run.mkdir()  # claim the number (another run may claim one at the same time)
            except FileExistsError:
                continue
            publish_dir(self.path, run)  # fsynced, then renamed over the empty claimed folder
            self.published = self.path = run
            return run

    def discard(self) -> None:
        """Remove the unpublished folder and the (then empty) folders it created."""
        if self.published is not None:
            return
        shutil.rmtree(self.path, ignore_errors=True)
        for folder in self._created:  # deepest first
            try:
                folder.rmdir()
            except OSError:
                break

    def discard_after(self, exc: BaseException) -> None:
        """:meth:`discard` the folder after ``exc`` made the run fail; if ``exc`` is an OSError
        about a file of the unpublished folder (a full disk, a file-size limit), raise it naming
        that file under ``root/<env_id>_<k>``, the run folder it was written for (the next free
        k), with ":data:`NOT_SAVED`" after its reason: the hidden name means nothing to the
        user. Otherwise return (the caller re-raises ``exc``)."""
        self.discard()
        name = getattr(exc, "filename", None) if isinstance(exc, OSError) else None
        if self.published is not None or not isinstance(name, str | os.PathLike):
            return
        try:
            inside = Path(name).relative_to(self.path)
        except ValueError:
            return
        shown = next_free_run_dir(self.root, self.env_id) / inside
        reason = f"{exc.strerror or exc} ({NOT_SAVED})"
        raise OSError(exc.errno, reason, str(shown)) from exc
