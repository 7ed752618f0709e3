"""Where a ``ucpr tune`` study lives: an embedded journal file in the run folder (Optuna's
``JournalStorage`` with a ``JournalFileBackend``, no server) or a PostgreSQL database that any
number of workers on any number of machines share.

Everything here checks before it writes: a malformed or unreachable URL, or a study of the same
name with another signature (search space, base config, objective/direction, budget, seeds),
raises :class:`~ucpr_gym.errors.CliError` before any study or file is created.

A journal whose last line is torn (a worker killed while it appended) is repaired when a worker
opens it (:func:`repair_journal`): Optuna reads past such a line, but the next append would
join it to a whole record and leave a line that no later read can decode.
"""

from __future__ import annotations

import contextlib
import fcntl
import json
import os
import re
import shutil
import sys
import time
import warnings
import zlib
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import optuna
import sqlalchemy
from optuna.storages.journal import JournalFileBackend, JournalFileSymlinkLock, JournalStorage
from sqlalchemy.engine import make_url

from ucpr_gym.errors import CliError
from ucpr_gym.training.sb3.factory import error_reason
from ucpr_gym.training.tune import heartbeat

__all__ = [
    "JOURNAL_NAME",
    "SIGNATURE_ATTR",
    "ask_lock",
    "check_study_name",
    "driver_url",
    "existing_study",
    "is_postgres",
    "open_storage",
    "open_study",
    "probe_postgres",
    "redacted",
    "repair_journal",
]

JOURNAL_NAME = "study.journal"
SIGNATURE_ATTR = "ucpr_tune"
_POSTGRES = ("postgresql", "postgres")
_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9._-]{0,99}$")


def check_study_name(name: str) -> str:
    """``name`` if it can be a folder name (letters, digits, ``._-``), else a CliError."""
    if not _NAME.match(name):
        raise CliError(
            f"--study-name {name!r}: use 1-100 letters, digits, '.', '_' or '-' "
            "(it names the run folder)"
        )
    return name


def is_postgres(url: str | None) -> bool:
    return url is not None and url.split(":", 1)[0].split("+", 1)[0] in _POSTGRES


def driver_url(url: str) -> str:
    """``url`` with the psycopg2 driver where it names none (SQLAlchemy 2.1 would pick
    psycopg 3, which the ``tune`` extra does not install); ``postgres://`` is accepted too."""
    scheme, sep, rest = url.partition("://")
    if sep and scheme in _POSTGRES:
        return f"postgresql+psycopg2://{rest}"
    return url


#: ``scheme://user:`` then the password, up to the last ``@`` (however malformed the rest).
_PASSWORD = re.compile(r"(?<=://)[^/@:]*:(.*)@")


def redacted(url: str, text: str | None = None) -> str:
    """``text`` (default: ``url`` itself) with the password of the database URL ``url``
    replaced by ``***``, found by its place in the text (so also in a URL no parser accepts)."""
    text = url if text is None else text
    found = _PASSWORD.search(url)
    return text.replace(found.group(1), "***") if found and found.group(1) else text


def probe_postgres(url: str) -> None:
    """Connect once (5 s timeout); a malformed or unreachable URL raises CliError (its
    password never shown)."""
    try:
        parsed = make_url(driver_url(url))
    except Exception as err:  # sqlalchemy.exc.ArgumentError and friends
        raise CliError(
            redacted(url, f"--storage {url!r} is not a database URL ({error_reason(err)})")
        ) from None
    if parsed.get_backend_name() not in _POSTGRES or not parsed.database:
        raise CliError(
            redacted(
                url,
                f"--storage {url!r}: expected postgresql://USER[:PASSWORD]@HOST[:PORT]/DATABASE",
            )
        )
    try:
        engine = sqlalchemy.create_engine(parsed, connect_args={"connect_timeout": 5})
        with engine.connect():
            pass
        engine.dispose()
    except Exception as err:  # OperationalError (refused, unknown host/db, auth), ...
        reason = " ".join(str(getattr(err, "orig", err)).split())[:200]
        shown = parsed.render_as_string(hide_password=True)
        raise CliError(redacted(url, f"--storage {shown}: cannot connect ({reason})")) from None


def open_storage(url: str | None, run_dir: Path, heartbeat_interval_s: float | None = None) -> Any:
    """The Optuna storage: PostgreSQL for a ``postgresql://`` URL, else the run folder's
    journal file (``run_dir`` must exist). With ``heartbeat_interval_s`` (a worker's storage)
    a database records Optuna's heartbeat of running trials and retries stale ones
    (:mod:`~ucpr_gym.training.tune.heartbeat`), and a torn journal is repaired first."""
    if is_postgres(url):
        beat: dict[str, Any] = {}
        if heartbeat_interval_s is not None:
            beat = {
                "heartbeat_interval": heartbeat_interval_s,
                "grace_period": heartbeat.grace_period_s(heartbeat_interval_s),
                "heartbeat_stale_trial_callback": heartbeat.retry_callback(),
            }
        engine = sqlalchemy.create_engine(driver_url(url), connect_args={"connect_timeout": 5})
        try:  # workers starting at once on a fresh database would all create Optuna's tables
            with _advisory_lock(engine, "ucpr_tune:schema"), warnings.catch_warnings():
                warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
                return optuna.storages.RDBStorage(
                    driver_url(url), engine_kwargs={"connect_args": {"connect_timeout": 5}}, **beat
                )
        finally:
            engine.dispose()
    journal = run_dir / JOURNAL_NAME
    if heartbeat_interval_s is not None:
        repair_journal(journal)
    try:
        return JournalStorage(JournalFileBackend(str(journal)))
    except (ValueError, KeyError, TypeError, AttributeError, IndexError) as err:
        # a line that is not JSON (UnicodeDecodeError, JSONDecodeError) or not Optuna's record
        raise CliError(
            f"{journal}: not an Optuna study journal ({error_reason(err, 120)}); move it away "
            "or give another --study-name"
        ) from None


def repair_journal(path: Path) -> Path | None:
    """Drop a torn last line of the journal ``path`` (one without its newline: the tail of a
    record whose writer was killed mid-write), after keeping the file as found in
    ``<path>.torn-<time>-<pid>``; says so on one stderr line and returns the copy's path
    (None when the file is whole or absent). It holds the journal's own lock, under which
    every append happens, so a record being written is never taken for a torn one."""
    if not path.is_file():
        return None
    lock = JournalFileSymlinkLock(str(path))
    lock.acquire()
    try:
        with open(path, "rb+") as fh:
            size = fh.seek(0, os.SEEK_END)
            keep = _whole_lines_end(fh, size)
            if keep == size:
                return None
            copy = path.with_name(
                f"{path.name}.torn-{time.strftime('%Y%m%d-%H%M%S')}-{os.getpid()}"
            )
            shutil.copyfile(path, copy)
            with open(copy, "rb") as kept:
                os.fsync(kept.fileno())
            fh.truncate(keep)
            fh.flush()
            os.fsync(fh.fileno())
    finally:
        lock.release()
    print(
        f"{path}: dropped its torn last record ({size - keep} bytes without a line end, a write "
        f"cut off by a crash); the file as found is kept as {copy}",
        file=sys.stderr,
        flush=True,
    )
    return copy


def _whole_lines_end(fh: Any, size: int, chunk: int = 1 << 16) -> int:
    """The offset just past the last newline of the open file ``fh`` of ``size`` bytes."""
    end = size
    while end > 0:
        start = max(0, end - chunk)
        fh.seek(start)
        at = fh.read(end - start).rfind(b"\n")
        if at >= 0:
            return start + at + 1
        end = start
    return 0


def _read_only_storage(url: str | None, run_dir: Path) -> Any | None:
    """The storage if it already holds data (a journal file or a reachable database)."""
    if is_postgres(url):
        return open_storage(url, run_dir)
    return open_storage(None, run_dir) if (run_dir / JOURNAL_NAME).is_file() else None


def existing_study(url: str | None, run_dir: Path, name: str) -> Any | None:
    """The study ``name`` if the storage has it (nothing is created), else None."""
    storage = _read_only_storage(url, run_dir)
    if storage is None or name not in optuna.study.get_all_study_names(storage):
        return None
    return optuna.load_study(study_name=name, storage=storage)


def _differences(stored: dict[str, Any], wanted: dict[str, Any]) -> list[str]:
    return sorted(k for k in set(stored) | set(wanted) if stored.get(k) != wanted.get(k))


def check_compatible(study: Any, signature: dict[str, Any], where: str) -> None:
    """Raise CliError unless ``study`` was created with ``signature`` (and its direction)."""
    want = optuna.study.StudyDirection[signature["direction"].upper()]
    if len(study.directions) != 1 or study.directions[0] != want:
        raise CliError(
            f"study {study.study_name!r} in {where} exists with another direction "
            f"({', '.join(d.name.lower() for d in study.directions)}, not "
            f"{signature['direction']} {signature['objective']}); use another --study-name"
        )
    stored = study.user_attrs.get(SIGNATURE_ATTR)
    if stored is None:
        raise CliError(
            f"study {study.study_name!r} in {where} was not made by ucpr tune; "
            "use another --study-name"
        )
    diff = _differences(stored, signature)
    if diff:
        raise CliError(
            f"study {study.study_name!r} in {where} exists with another {', '.join(diff)} "
            "(search space, base config, objective, budget or seeds); use another --study-name"
        )


def open_study(
    storage: Any, where: str, name: str, signature: dict[str, Any], sampler: Any, pruner: Any
) -> Any:
    """Create or join the study ``name`` in ``storage`` and record ``signature`` in it."""
    study = optuna.create_study(
        storage=storage,
        study_name=name,
        direction=signature["direction"],
        sampler=sampler,
        pruner=pruner,
        load_if_exists=True,
    )
    if SIGNATURE_ATTR not in study.user_attrs:  # the creator (or a worker racing it) records it
        study.set_user_attr(SIGNATURE_ATTR, json.loads(json.dumps(signature)))
    check_compatible(study, signature, where)
    return study


def describe(url: str | None, run_dir: Path) -> str:
    """The storage as a message names it (no password)."""
    if is_postgres(url):
        return make_url(driver_url(url)).render_as_string(hide_password=True)
    return str(run_dir / JOURNAL_NAME)


@contextlib.contextmanager
def _advisory_lock(engine: Any, name: str) -> Iterator[None]:
    """A PostgreSQL session-level advisory lock on ``name`` (held on its own connection)."""
    key = zlib.crc32(name.encode()) - 2**31
    with engine.connect() as conn:
        conn.execute(sqlalchemy.text("SELECT pg_advisory_lock(:k)"), {"k": key})
        conn.commit()
        try:
            yield
        finally:
            conn.execute(sqlalchemy.text("SELECT pg_advisory_unlock(:k)"), {"k": key})
            conn.commit()


@contextlib.contextmanager
def ask_lock(storage: Any, study_name: str, run_dir: Path) -> Iterator[None]:
    """Serialise "count the trials, then ask for one" among all workers of ``study``, so that
    the study ends with exactly ``--n-trials`` trials: a PostgreSQL advisory lock for a
    database, an ``flock`` next to the journal file otherwise."""
    engine = getattr(storage, "engine", None)
    if engine is not None and engine.dialect.name == "postgresql":
        with _advisory_lock(engine, f"ucpr_tune:{study_name}"):
            yield
        return
    with open(run_dir / f"{JOURNAL_NAME}.ask.lock", "a") as fh:
        fcntl.flock(fh, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(fh, fcntl.LOCK_UN)
