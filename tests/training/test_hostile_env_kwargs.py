"""An env keyword the env does not take, given to ``ucpr evaluate`` or ``ucpr imitate`` by a
flag or by a run folder's ``config.yml``: one line naming it, exit 2, nothing written (as
``ucpr train`` refuses it)."""

from __future__ import annotations

import pytest
import yaml

pytest.importorskip("stable_baselines3")

from agents import evaluate as ev  # noqa: E402
from agents import imitate as im  # noqa: E402
from tests.cli_checks import exit2  # noqa: E402


def _run_folder(tmp_path, env_kwargs):
    """A run folder whose config.yml names ``env_kwargs`` (the env is made before the model
    is read, so the model file's contents do not matter here)."""
    run = tmp_path / "run"
    run.mkdir()
    (run / "model.zip").write_bytes(b"")
    cfg = {"env": "UCPR-v0", "algo": "ppo", "env_kwargs": env_kwargs}
    (run / "config.yml").write_text(yaml.safe_dump(cfg))
    return run


def test_evaluate_refuses_an_unknown_env_kwarg_flag(tmp_path, capsys):
    out = tmp_path / "out"
    argv = ["--env", "UCPR-v0", "--baselines", "zero", "--episodes", "1", "--out", str(out)]
    err = exit2(ev.main, [*argv, "--env-kwargs", "notakwarg=1"], capsys)
    assert "notakwarg" in err and "UCPR-v0" in err
    assert not out.exists()


def test_evaluate_refuses_an_unknown_env_kwarg_in_config_yml(tmp_path, capsys):
    out = tmp_path / "out"
    run = _run_folder(tmp_path, {"notakwarg": 1})
    argv = ["--env", "UCPR-v0", "--model", str(run), "--baselines", "none", "--out", str(out)]
    err = exit2(ev.main, argv, capsys)
    assert "notakwarg" in err and "env_kwargs" in err
    assert not out.exists()


def test_imitate_refuses_an_unknown_env_kwarg_flag(tmp_path, capsys):
    runs = tmp_path / "runs"
    argv = ["--env", "UCPR-v0", "--episodes", "1", "--dagger", "0", "-f", str(runs)]
    err = exit2(im.main, [*argv, "--env-kwargs", "notakwarg=1"], capsys)
    assert "notakwarg" in err and "UCPR-v0" in err
    assert not runs.exists()


def test_imitate_refuses_an_unknown_env_kwarg_in_its_config(tmp_path, capsys):
    runs = tmp_path / "runs"
    config = tmp_path / "ppo.yaml"
    section = {"n_timesteps": 64, "policy_kwargs": {"net_arch": [8]}, "normalize": True}
    config.write_text(yaml.safe_dump({"UCPR-v0": {**section, "env_kwargs": {"notakwarg": 1}}}))
    argv = ["--env", "UCPR-v0", "--episodes", "1", "--dagger", "0", "-f", str(runs)]
    err = exit2(im.main, [*argv, "--config", str(config)], capsys)
    assert "notakwarg" in err
    assert not runs.exists()
