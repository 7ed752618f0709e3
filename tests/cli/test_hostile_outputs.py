"""`--out` against hostile destinations: every kind of file, read-only targets, signals, full
disks and file-size limits. Each case: one stderr line, exit 2 (130 for SIGINT), nothing left."""

from __future__ import annotations

import errno
import os
import resource
import signal
import stat
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from tests.cli_checks import exec_after_fork
from ucpr_gym.cli import main
from ucpr_gym.cli.command import (
    TMP_PREFIX,
    CliError,
    atomic_output,
    clean_stale_partials,
    writes_in_place,
)

PLAN = ["plan", "--method", "quintic", "--dt", "0.05"]
HEADER = "t,x,y,z,vx,vy,vz,ax,ay,az,l1,l2,l3,T1,T2,T3"
REPO = Path(__file__).resolve().parents[2]


def _partials(directory: Path) -> list[Path]:
    return [p for p in directory.iterdir() if p.name.startswith(TMP_PREFIX)]


def _run_main(argv, capsys) -> tuple[int, str]:
    code = main(argv)
    err = capsys.readouterr().err.strip()
    assert "Traceback" not in err
    return code, err


def _fails(argv, capsys) -> str:
    code, err = _run_main(argv, capsys)
    assert code == 2
    assert err and "\n" not in err, err
    return err


def _env() -> dict[str, str]:
    return {**os.environ, "PYTHONPATH": str(REPO)}


# --- kinds of destination ---------------------------------------------------------------------


def test_regular_file_is_replaced_atomically_and_keeps_its_mode(tmp_path, capsys):
    out = tmp_path / "plan.csv"
    out.write_text("old\n")
    os.chmod(out, 0o640)
    code, _ = _run_main([*PLAN, "--out", str(out)], capsys)
    assert code == 0
    assert out.read_text().startswith(HEADER)
    assert stat.S_IMODE(out.stat().st_mode) == 0o640
    assert not _partials(tmp_path)


def test_symlink_is_followed_and_stays_a_link(tmp_path, capsys):
    target = tmp_path / "data" / "plan.csv"
    target.parent.mkdir()
    target.write_text("old\n")
    link = tmp_path / "link.csv"
    link.symlink_to(target)
    code, _ = _run_main([*PLAN, "--out", str(link)], capsys)
    assert code == 0
    assert link.is_symlink() and link.resolve() == target.resolve()
    assert target.read_text().startswith(HEADER)
    assert not _partials(tmp_path) and not _partials(target.parent)


def test_dangling_symlink_creates_its_target(tmp_path, capsys):
    target = tmp_path / "new.csv"
    link = tmp_path / "link.csv"
    link.symlink_to(target)
    assert main([*PLAN, "--out", str(link)]) == 0
    assert link.is_symlink() and target.read_text().startswith(HEADER)


def test_read_only_file_is_refused_unless_force(tmp_path, capsys):
    out = tmp_path / "plan.csv"
    out.write_text("keep me\n")
    os.chmod(out, 0o444)
    err = _fails([*PLAN, "--out", str(out)], capsys)
    assert "read-only" in err and "--force" in err
    assert out.read_text() == "keep me\n" and stat.S_IMODE(out.stat().st_mode) == 0o444
    assert not _partials(tmp_path)
    code, _ = _run_main([*PLAN, "--force", "--out", str(out)], capsys)
    assert code == 0
    assert out.read_text().startswith(HEADER)
    assert stat.S_IMODE(out.stat().st_mode) == 0o444  # replaced, not re-moded


def test_fifo_is_written_in_place(tmp_path, capsys):
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    got: list[bytes] = []
    reader = threading.Thread(target=lambda: got.append(fifo.read_bytes()), daemon=True)
    reader.start()
    code, _ = _run_main([*PLAN, "--out", str(fifo)], capsys)
    reader.join(timeout=30)
    assert code == 0
    assert got and got[0].decode().startswith(HEADER)
    assert stat.S_ISFIFO(os.stat(fifo).st_mode)
    assert not _partials(tmp_path)


def _devnull_siblings() -> list[str]:
    folder, name = os.path.split(os.devnull)
    return sorted(n for n in os.listdir(folder) if n.startswith((name, TMP_PREFIX)))


def test_devnull_is_written_in_place(tmp_path, capsys):
    before = _devnull_siblings()
    code, _ = _run_main([*PLAN, "--out", os.devnull, "--plot", str(tmp_path / "p.png")], capsys)
    assert code == 0
    assert stat.S_ISCHR(os.stat(os.devnull).st_mode)
    assert _devnull_siblings() == before  # nothing written next to the device either
    assert (tmp_path / "p.png").read_bytes()[:4] == b"\x89PNG"


def test_char_device_node_in_tmp_is_written_in_place(tmp_path, capsys):
    node = tmp_path / "null"
    try:
        os.mknod(node, stat.S_IFCHR | 0o666, os.makedev(1, 3))  # a /dev/null node
        node.write_bytes(b"probe")  # nodev mounts refuse to open device nodes
    except (PermissionError, OSError):
        pytest.skip("cannot create or open a device node here")
    code, _ = _run_main([*PLAN, "--out", str(node)], capsys)
    assert code == 0
    assert stat.S_ISCHR(os.stat(node).st_mode)
    assert not _partials(tmp_path)


def test_writes_in_place_classifies_destinations(tmp_path):
    fifo, link, regular = tmp_path / "fifo", tmp_path / "link", tmp_path / "r.csv"
    os.mkfifo(fifo)
    link.symlink_to(fifo)
    regular.write_text("x")
    for path in ("-", "/dev/stdout", "/dev/fd/1", os.devnull, fifo, link):
        assert writes_in_place(Path(path)), path
    for path in (regular, tmp_path / "new.csv", tmp_path):
        assert not writes_in_place(path), path


def test_directory_is_refused(tmp_path, capsys):
    err = _fails([*PLAN, "--out", str(tmp_path)], capsys)
    assert "is a directory" in err


def test_stdout_dash_gets_the_csv_and_status_goes_to_stderr(tmp_path):
    res = subprocess.run(
        [sys.executable, "-m", "ucpr_gym.cli", *PLAN, "--out", "-"],
        capture_output=True,
        text=True,
        env=_env(),
        cwd=tmp_path,
        check=False,
        timeout=120,
    )
    assert res.returncode == 0, res.stderr
    lines = res.stdout.splitlines()
    assert lines[0] == HEADER and len(lines) == 1 + 1601  # 80 s every 0.05 s
    assert "wrote -" in res.stderr
    assert not list(tmp_path.iterdir())


def test_unwritable_directory_is_one_line(tmp_path, capsys, monkeypatch):
    out = tmp_path / "plan.csv"
    if os.geteuid() != 0:
        os.chmod(tmp_path, 0o555)
    else:  # root writes anywhere: make creating the temporary directory fail as it would

        def denied(*args, **kwargs):
            raise PermissionError(errno.EACCES, "Permission denied")

        monkeypatch.setattr("tempfile.mkdtemp", denied)
    try:
        err = _fails([*PLAN, "--out", str(out)], capsys)
    finally:
        os.chmod(tmp_path, 0o755)
    assert "Permission denied" in err and not out.exists() and not _partials(tmp_path)


def _chattr(flag: str, *paths: Path) -> bool:
    try:
        res = subprocess.run(["chattr", flag, *map(str, paths)], capture_output=True, check=False)
    except OSError:
        return False
    return res.returncode == 0


def test_immutable_file_and_directory_are_one_line(tmp_path, capsys):
    out = tmp_path / "plan.csv"
    out.write_text("old\n")
    locked = tmp_path / "locked"
    locked.mkdir()
    if not _chattr("+i", out, locked):
        pytest.skip("chattr +i is not available here (needs root and a supporting filesystem)")
    try:
        err = _fails([*PLAN, "--out", str(out)], capsys)
        assert "not writable" in err
        err = _fails([*PLAN, "--force", "--out", str(out)], capsys)
        assert "Operation not permitted" in err
        err = _fails([*PLAN, "--out", str(locked / "plan.csv")], capsys)
        assert "Operation not permitted" in err
    finally:
        _chattr("-i", out, locked)
    assert out.read_text() == "old\n" and not _partials(tmp_path) and not list(locked.iterdir())


def test_replace_failure_is_one_line_and_leaves_nothing(tmp_path, monkeypatch):
    out = tmp_path / "plan.csv"
    out.write_text("old\n")

    def immutable(src, dst):
        raise PermissionError(errno.EPERM, "Operation not permitted")

    monkeypatch.setattr(os, "replace", immutable)
    with pytest.raises(CliError, match="Operation not permitted"):
        with atomic_output(out) as tmp:
            tmp.write_text("new\n")
    assert out.read_text() == "old\n" and not _partials(tmp_path)


def test_full_disk_is_one_line_and_leaves_nothing(tmp_path):
    out = tmp_path / "plan.csv"
    out.write_text("old\n")
    with pytest.raises(CliError, match="No space left on device"):
        with atomic_output(out) as tmp:
            tmp.write_text("partial")
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
    assert out.read_text() == "old\n" and not _partials(tmp_path)


def test_full_device_is_one_line(capsys):
    if not os.path.exists("/dev/full") or not stat.S_ISCHR(os.stat("/dev/full").st_mode):
        pytest.skip("no /dev/full")
    err = _fails([*PLAN, "--out", "/dev/full"], capsys)  # written in place: ENOSPC
    assert "No space left on device" in err
    assert stat.S_ISCHR(os.stat("/dev/full").st_mode)


def test_file_size_limit_is_one_line_and_leaves_nothing(tmp_path):
    out = tmp_path / "plan.csv"
    out.write_text("old\n")
    limit = 200_000  # bytes; the CSV at dt 0.05 is ~250 kB

    def small_files():
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))  # SIGXFSZ left at default

    with exec_after_fork():
        res = subprocess.run(
            [sys.executable, "-m", "ucpr_gym.cli", *PLAN, "--out", str(out)],
            capture_output=True,
            text=True,
            env=_env(),
            preexec_fn=small_files,
            check=False,
            timeout=120,
        )
    assert res.returncode == 2, (res.returncode, res.stderr)  # not killed by SIGXFSZ
    err = res.stderr.strip()
    assert "\n" not in err and "File too large" in err, err
    assert out.read_text() == "old\n" and not _partials(tmp_path)


# --- signals and stale temporaries ------------------------------------------------------------


def _default_sigint() -> None:
    # A shell starts background jobs with SIGINT ignored, and Python then installs no
    # KeyboardInterrupt handler; the child gets the disposition a terminal's Ctrl-C meets.
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _start_slow_plan(tmp_path: Path, out: Path) -> subprocess.Popen:
    # ~0.4 M samples: long enough to catch it while it writes
    with exec_after_fork():
        return subprocess.Popen(
            [sys.executable, "-m", "ucpr_gym.cli", "plan", "--method", "quintic"]
            + ["--dt", "2e-4", "--out", str(out)],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            env=_env(),
            preexec_fn=_default_sigint,
        )


def _wait_for_partial(proc: subprocess.Popen, directory: Path, timeout_s: float = 60) -> None:
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        if _partials(directory):
            time.sleep(0.2)  # inside the write
            return
        assert proc.poll() is None, proc.communicate()
        time.sleep(0.02)
    proc.kill()
    pytest.fail("no temporary output appeared")


@pytest.mark.parametrize(
    ("sig", "code", "word"),
    [(signal.SIGINT, 130, "interrupted"), (signal.SIGTERM, 143, "terminated")],
)
def test_signal_during_write_leaves_nothing(tmp_path, sig, code, word):
    out = tmp_path / "plan.csv"
    out.write_text("old\n")
    proc = _start_slow_plan(tmp_path, out)
    _wait_for_partial(proc, tmp_path)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == code, err
    assert err.strip() == f"ucpr plan: {word}"
    assert out.read_text() == "old\n" and not _partials(tmp_path)


def test_sigkill_leftover_is_harmless_and_cleaned_by_the_next_run(tmp_path, capsys):
    out = tmp_path / "plan.csv"
    proc = _start_slow_plan(tmp_path, out)
    _wait_for_partial(proc, tmp_path)
    proc.kill()
    proc.communicate(timeout=60)
    left = _partials(tmp_path)
    assert left and not out.exists()
    assert not list(tmp_path.glob("*.csv"))  # a glob for outputs does not see the leftover
    assert main([*PLAN, "--out", str(out)]) == 0
    assert not _partials(tmp_path) and out.exists()


def test_partials_of_live_processes_are_kept(tmp_path):
    mine = tmp_path / f"{TMP_PREFIX}{os.getpid()}-abc"
    mine.mkdir()
    dead_pid = subprocess.Popen([sys.executable, "-c", "pass"])
    dead_pid.wait()
    dead = tmp_path / f"{TMP_PREFIX}{dead_pid.pid}-xyz"
    dead.mkdir()
    (dead / "plan.csv").write_text("partial")
    other = tmp_path / ".ucpr-notes"
    other.mkdir()
    clean_stale_partials(tmp_path)
    assert mine.exists() and other.exists() and not dead.exists()
