"""Durable folders (ucpr_gym/durable.py): every file and the rename are fsynced, an existing
folder is replaced whole (atomic swap, or the two-rename fallback), nothing is left behind."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from ucpr_gym import durable
from ucpr_gym.durable import TMP_PREFIX, naming_file, publish_dir, replace_file, staging_dir


def _stage(parent: Path, files: dict[str, str]) -> Path:
    staged = staging_dir(parent)
    for name, text in files.items():
        (staged / name).parent.mkdir(parents=True, exist_ok=True)
        (staged / name).write_text(text)
    return staged


@pytest.fixture
def fsynced(monkeypatch):
    """The real paths of every descriptor passed to os.fsync."""
    seen: list[str] = []
    real = os.fsync

    def record(fd: int) -> None:
        seen.append(os.readlink(f"/proc/self/fd/{fd}"))
        real(fd)

    monkeypatch.setattr(durable.os, "fsync", record)
    return seen


def test_publish_fsyncs_every_file_and_folder_and_the_rename(tmp_path, fsynced):
    staged = _stage(tmp_path, {"a.csv": "1", "sub/b.png": "2"})
    publish_dir(staged, tmp_path / "out")
    synced = {Path(p) for p in fsynced}
    assert {staged / "a.csv", staged / "sub" / "b.png", staged / "sub", staged} <= synced
    assert fsynced[-1] == str(tmp_path)  # the parent, after the rename
    assert (tmp_path / "out" / "sub" / "b.png").read_text() == "2"


@pytest.mark.parametrize("exchange", [True, False])
def test_publish_replaces_an_existing_folder_whole(tmp_path, monkeypatch, exchange):
    if not exchange:
        monkeypatch.setattr(durable, "_exchange", lambda a, b: False)
    out = tmp_path / "out"
    out.mkdir()
    (out / "old.png").write_text("old")
    (out / "results.csv").write_text("old")
    publish_dir(_stage(tmp_path, {"results.csv": "new"}), out)
    assert sorted(os.listdir(out)) == ["results.csv"]
    assert (out / "results.csv").read_text() == "new"
    assert sorted(os.listdir(tmp_path)) == ["out"]  # no staging or old folder left


def test_publish_over_an_empty_claimed_folder_and_a_new_name(tmp_path):
    (tmp_path / "claimed").mkdir()
    publish_dir(_stage(tmp_path, {"x": "1"}), tmp_path / "claimed")
    publish_dir(_stage(tmp_path, {"y": "2"}), tmp_path / "new")
    assert (tmp_path / "claimed" / "x").read_text() == "1"
    assert (tmp_path / "new" / "y").read_text() == "2"
    assert not [n for n in os.listdir(tmp_path) if n.startswith(TMP_PREFIX)]


def test_naming_file_names_the_file_a_bare_oserror_came_from(tmp_path):
    with pytest.raises(OSError) as exc, naming_file(tmp_path / "f.png"):
        raise OSError(27, "File too large")
    assert exc.value.filename == str(tmp_path / "f.png") and exc.value.errno == 27
    with pytest.raises(OSError) as exc, naming_file(tmp_path / "f.png"):
        raise OSError(2, "No such file", "other")
    assert exc.value.filename == "other"


def test_replace_file_keeps_the_mode_and_a_failed_write_leaves_the_file_as_it_was(tmp_path):
    dest = tmp_path / "board.csv"
    dest.write_text("old\n")
    dest.chmod(0o640)
    replace_file(dest, "new\n")
    assert dest.read_text() == "new\n" and dest.stat().st_mode & 0o777 == 0o640
    with pytest.raises(UnicodeEncodeError):
        replace_file(dest, "half\n\udcff")  # fails while writing
    assert dest.read_text() == "new\n" and sorted(p.name for p in tmp_path.iterdir()) == [
        "board.csv"
    ]


def _killed_mid_write(dest: Path) -> Path:
    """The partial file a ``replace_file(dest)`` killed by SIGKILL between its write and its
    rename leaves (a real writer process, its real file)."""
    import subprocess
    import sys

    code = (
        "import os, signal, sys\n"
        "from ucpr_gym import durable\n"
        "os.replace = lambda *a: os.kill(os.getpid(), signal.SIGKILL)\n"
        "durable.replace_file(sys.argv[1], 'half\\n')\n"
    )
    before = set(dest.parent.iterdir())
    res = subprocess.run([sys.executable, "-c", code, str(dest)], check=False, timeout=60)
    assert res.returncode == -9
    (left,) = set(dest.parent.iterdir()) - before
    assert left.name.startswith(TMP_PREFIX) and left.read_text() == "half\n"
    return left


def _age(path: Path, seconds: float) -> None:
    import time

    os.utime(path, (time.time() - seconds, time.time() - seconds))


def test_replace_file_removes_the_stale_partial_of_a_killed_write_of_the_same_file(tmp_path):
    dest, other = tmp_path / "board.csv", tmp_path / "notes.csv"
    dest.write_text("old\n")
    stale, fresh = _killed_mid_write(dest), _killed_mid_write(dest)
    other_stale = _killed_mid_write(other)
    for path in (stale, other_stale):
        _age(path, durable.STALE_PARTIAL_AGE_S + 60)
    _age(fresh, durable.STALE_PARTIAL_AGE_S - 60)  # its writer might be alive elsewhere
    live = tmp_path / f"{TMP_PREFIX}{os.getpid()}-board.csv.live"
    live.write_text("being written")
    _age(live, 10 * durable.STALE_PARTIAL_AGE_S)  # a live writer, however old: kept
    folder = tmp_path / f"{stale.name}.d"
    folder.mkdir()
    _age(folder, 10 * durable.STALE_PARTIAL_AGE_S)  # a folder is never a partial file
    assert dest.read_text() == "old\n"
    replace_file(dest, "new\n")
    assert dest.read_text() == "new\n"
    assert not stale.exists()
    assert fresh.exists() and live.exists() and folder.exists()
    assert other_stale.exists()  # another destination's: removed by its own next write
    replace_file(other, "x\n")
    assert not other_stale.exists()
