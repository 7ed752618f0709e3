"""``ucpr evaluate`` publishes its output folder whole: a failed second run (a file-size limit,
as on a full disk) leaves the first run's folder byte for byte, the error names the file; a
successful one leaves no file of the old run; a folder of other files is refused untouched."""

from __future__ import annotations

import os
import resource
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("matplotlib")

from tests.cli_checks import exec_after_fork  # noqa: E402
from ucpr_gym.cli import main  # noqa: E402
from ucpr_gym.durable import TMP_PREFIX  # noqa: E402
from ucpr_gym.training.evaluate.outputs import MANIFEST  # noqa: E402

REPO = Path(__file__).resolve().parents[2]
# --no-progress: the tests read stderr for the one-line error alone (the bars go there too)
ARGS = ["evaluate", "--env", "UCPR-v0", "--episodes", "1", "--no-progress"]
ARGS += ["--env-kwargs", "speed=16"]


def _snapshot(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir())}


def _limit_file_size() -> None:
    resource.setrlimit(resource.RLIMIT_FSIZE, (60_000, 60_000))  # the figures are larger


def test_a_failed_second_evaluation_leaves_the_first_one_whole(tmp_path):
    out = tmp_path / "eval"
    assert main([*ARGS, "--baselines", "zero", "--out", str(out)]) == 0
    before = _snapshot(out)
    assert "tracking_error.png" in before and "results.csv" in before
    with exec_after_fork():
        res = subprocess.run(
            [sys.executable, "-m", "ucpr_gym.cli", *ARGS, "--baselines", "zero,integral"]
            + ["--out", str(out)],
            capture_output=True,
            text=True,
            preexec_fn=_limit_file_size,
            env={**os.environ, "PYTHONPATH": str(REPO)},
            check=False,
        )
    assert res.returncode == 2, res.stderr
    err = res.stderr.strip()
    assert len(err.splitlines()) == 1 and err.startswith("ucpr evaluate: error: --out")
    assert f"cannot write {out}/" in err and ".png (File too large)" in err
    assert "is as it was" in err
    assert _snapshot(out) == before
    assert sorted(os.listdir(tmp_path)) == ["eval"]  # no staging folder left


def test_a_second_evaluation_replaces_every_file_of_the_first(tmp_path):
    out = tmp_path / "eval"
    assert main([*ARGS, "--baselines", "zero", "--out", str(out)]) == 0
    (out / "cables_old.png").write_bytes(b"from the first run")  # a file the new run won't write
    with open(out / MANIFEST, "a") as fh:
        fh.write("cables_old.png\n")
    mode = 0o750
    os.chmod(out, mode)
    assert main([*ARGS, "--baselines", "integral", "--out", str(out)]) == 0
    assert not (out / "cables_old.png").exists()
    assert "| integral | 1 |" in (out / "results.md").read_text()
    assert "zero" not in (out / "results.csv").read_text()
    assert set((out / MANIFEST).read_text().split()) == set(os.listdir(out)) - {MANIFEST}
    assert os.stat(out).st_mode & 0o777 == mode
    assert not [n for n in os.listdir(tmp_path) if n.startswith(TMP_PREFIX)]


@pytest.mark.parametrize(
    "files",
    [{"notes.txt": "mine"}, {"README.md": "mine"}, {"results.md": "r", "data.npz": "x"}],
)
def test_a_folder_of_other_files_is_refused_before_any_work(tmp_path, capsys, files):
    out = tmp_path / "mine"
    out.mkdir()
    for name, text in files.items():
        (out / name).write_text(text)
    assert main([*ARGS, "--baselines", "zero", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "replaces the whole folder" in err
    assert any(name in err for name in files)
    assert {p.name: p.read_text() for p in out.iterdir()} == files
    assert sorted(os.listdir(tmp_path)) == ["mine"]


def test_an_evaluation_folder_written_before_the_manifest_is_replaced(tmp_path):
    out = tmp_path / "eval"
    out.mkdir()
    for name in ("results.md", "results.csv", "cables.png"):
        (out / name).write_text("old")
    assert main([*ARGS, "--baselines", "zero", "--out", str(out)]) == 0
    assert (out / "results.md").read_text() != "old"
    assert not (out / "cables.png").exists() or (out / "cables.png").read_bytes() != b"old"
