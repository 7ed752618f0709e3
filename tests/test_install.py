"""The wheel installs and its commands work from a directory outside the repository.

Builds the wheel from a copy of the source tree, installs it (without dependencies) into a
fresh virtual environment and runs ``ucpr train`` and ``ucpr evaluate`` for a few hundred steps
from a temporary directory, with ``PYTHONPATH`` cleared. The dependencies (torch, SB3,
gymnasium, pybullet) come from the environment running the tests: the new venv sees its
site-packages through a ``.pth`` line, which adds that directory to ``sys.path`` *after* the
venv's own and does not process the ``.pth`` files in it, so an editable install of the
checkout there stays inactive. The test asserts that ``ucpr_gym`` and its configs are imported
from the venv, i.e. from the wheel.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import sysconfig
from pathlib import Path

import pytest
import yaml

REPO = Path(__file__).resolve().parents[1]
pytestmark = pytest.mark.slow


def _run(cmd: list[str], cwd: Path, env: dict[str, str]) -> str:
    res = subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True, check=False)
    assert res.returncode == 0, f"{cmd}\n{res.stdout}\n{res.stderr}"
    return res.stdout


def test_wheel_installs_and_trains_from_anywhere(tmp_path):
    pytest.importorskip("stable_baselines3")
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME")}
    src = tmp_path / "src"
    shutil.copytree(
        REPO,
        src,
        ignore=shutil.ignore_patterns(
            ".git", ".venv", "runs", "build", "dist", "*.egg-info", "__pycache__", ".*_cache"
        ),
    )
    dist = tmp_path / "dist"
    _run(
        [sys.executable, "-m", "pip", "wheel", str(src), "--no-deps", "--no-build-isolation"]
        + ["--no-index", "-q", "-w", str(dist)],
        tmp_path,
        env,
    )
    (wheel,) = dist.glob("ucpr_gym-*.whl")

    venv = tmp_path / "venv"
    _run([sys.executable, "-m", "venv", "--system-site-packages", str(venv)], tmp_path, env)
    py = venv / "bin" / "python"
    site = Path(
        _run(
            [str(py), "-c", "import site; print(site.getsitepackages()[0])"], tmp_path, env
        ).strip()
    )
    (site / "_test_deps.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    _run(
        [str(py), "-m", "pip", "install", "-q", "--no-deps", "--no-index", str(wheel)],
        tmp_path,
        env,
    )

    work = tmp_path / "elsewhere"
    work.mkdir()
    where = _run(
        [
            str(py),
            "-c",
            "import ucpr_gym, ucpr_gym.config_io as c; print(ucpr_gym.__file__); "
            "print(c.CONFIG_DIR)",
        ],
        work,
        env,
    ).split()
    assert all(Path(p).is_relative_to(venv) for p in where), where
    assert (Path(where[0]).parent / "py.typed").is_file()
    res = subprocess.run([str(py), "-c", "import agents"], cwd=work, env=env, capture_output=True)
    assert res.returncode != 0  # the repository's shims are not part of the wheel

    ucpr = str(venv / "bin" / "ucpr")
    assert _run([ucpr, "--version"], work, env).startswith("ucpr_gym 0.1.0 (python ")
    out = _run(
        [ucpr, "train", "--env", "UCPR-v0", "--algo", "ppo", "-n", "300", "--n-envs", "1"]
        + ["--eval-freq", "0", "--no-progress", "--env-kwargs", "speed=16", "-f", "runs"],
        work,
        env,
    )
    run = work / "runs" / "ppo" / "UCPR-v0_1"
    assert "trained 512 steps (asked for 300; PPO trains whole rollouts)" in out
    assert "run saved to runs/ppo/UCPR-v0_1" in out
    cfg = yaml.safe_load((run / "config.yml").read_text())
    assert Path(cfg["config"]).is_relative_to(venv)  # the shipped configs/agents/ppo_ucpr.yaml
    assert cfg["n_timesteps_trained"] == 512
    out = _run(
        [ucpr, "evaluate", "--env", "UCPR-v0", "--model", "runs/ppo/UCPR-v0_1", "--episodes"]
        + ["2", "--out", "eval"],
        work,
        env,
    )
    table = (work / "eval" / "results.md").read_text()
    for name in ("ppo:UCPR-v0_1", "| zero | 2 |", "| integral | 2 |", "| cascade | 2 |"):
        assert name in table
    assert "results: eval/results.md" in out
    # the pretrained agents ship inside the wheel and evaluate from there
    listing = _run([ucpr, "pretrained"], work, env)
    assert "pretrained:UCPR-v0 " in listing
    out = _run(
        [ucpr, "evaluate", "--env", "UCPR-v0", "--model", "pretrained:UCPR-v0", "--episodes"]
        + ["1", "--baselines", "none", "--out", "eval_pretrained"],
        work,
        env,
    )
    assert "| pretrained:UCPR-v0 | 1 |" in (work / "eval_pretrained" / "results.md").read_text()
