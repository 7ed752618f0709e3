"""Hostile ``ucpr tune`` space files: a non-string ``base``, a ``base`` that is some other text
file (never echoed), SB3 hyperparameters out of their range (refused before any study is
written), and the YAML every tune module reads and writes going through the hardened
``config_io`` loader and dumper (an alias bomb refused fast)."""

from __future__ import annotations

import re
import time
from pathlib import Path

import pytest

pytest.importorskip("optuna")
pytest.importorskip("stable_baselines3")

import optuna  # noqa: E402

from tests.cli_checks import exit2  # noqa: E402
from tests.test_hostile_yaml import BOMB  # noqa: E402
from tests.training.test_tune import BASE, SPACE  # noqa: E402
from ucpr_gym.config_io import ConfigError  # noqa: E402
from ucpr_gym.training.tune import trial as tune_trial  # noqa: E402
from ucpr_gym.training.tune.space import load_space  # noqa: E402

PACKAGE = Path(__file__).resolve().parents[2] / "ucpr_gym"


def _tune(tmp_path: Path, space_text: str, capsys) -> str:
    from ucpr_gym.cli.tune import main

    (tmp_path / "base.yaml").write_text(BASE)
    space = tmp_path / "space.yaml"
    space.write_text(space_text)
    runs = tmp_path / "runs"
    argv = ["--env", "UCPR-v0", "--algo", "ppo", "-n", "64", "--space", str(space), "-f",
            str(runs), "--n-trials", "1"]  # fmt: skip
    err = exit2(main, argv, capsys)
    assert not runs.exists()  # no study, no journal, no run folder
    return err


def _params(text: str) -> str:
    return SPACE.split("params:")[0] + "params:\n" + text


@pytest.mark.parametrize("base", ["5", "[a, b]", "{x: 1}", "''", "true"])
def test_a_base_that_is_not_a_path_is_one_line(tmp_path, capsys, base):
    err = _tune(tmp_path, _params("  gamma: {distribution: float, low: 0.9, high: 0.99}\n")
                .replace("base: base.yaml", f"base: {base}"), capsys)  # fmt: skip
    assert "base must be the path of an agents config" in err


def test_a_base_that_is_another_text_file_is_not_echoed(tmp_path, capsys):
    secret = tmp_path / "secret.txt"
    secret.write_text("root:x:0:0:the-secret-line:/root:/bin/bash\n" * 20)
    err = _tune(tmp_path, _params("").replace("base: base.yaml", f"base: {secret}"), capsys)
    assert "not a hyperparameter file" in err and str(secret) in err
    assert "secret-line" not in err and "root" not in err.replace(str(tmp_path), "")


OUT_OF_RANGE = {
    "n_epochs_negative": ("  n_epochs: {distribution: int, low: -3, high: 4}\n", "n_epochs"),
    "n_epochs_zero_choice": (
        "  n_epochs: {distribution: categorical, choices: [0, 5]}\n",
        "n_epochs",
    ),  # fmt: skip
    "n_epochs_float": ("  n_epochs: {distribution: float, low: 2.0, high: 4.0}\n", "integer"),
    "n_steps": ("  n_steps: {distribution: int, low: 0, high: 64}\n", "n_steps"),
    "batch_size": ("  batch_size: {distribution: categorical, choices: [1, 32]}\n", "batch_size"),
    "gamma": ("  gamma: {distribution: float, low: 0.9, high: 1.5}\n", "gamma"),
    "gae_lambda": ("  gae_lambda: {distribution: float, low: -0.5, high: 0.9}\n", "gae_lambda"),
    "learning_rate": (
        "  learning_rate: {distribution: float, low: 0.0, high: 0.1}\n",
        "learning_rate",
    ),  # fmt: skip
    "clip_range": ("  clip_range: {distribution: float, low: -0.1, high: 0.3}\n", "clip_range"),
    "ent_coef": ("  ent_coef: {distribution: float, low: -0.01, high: 0.01}\n", "ent_coef"),
    "max_grad_norm": (
        "  max_grad_norm: {distribution: categorical, choices: [0, 0.5]}\n",
        "max_grad_norm",
    ),  # fmt: skip
}


@pytest.mark.parametrize("case", OUT_OF_RANGE)
def test_hyperparameters_out_of_range_are_refused_before_any_study(tmp_path, capsys, case):
    params, name = OUT_OF_RANGE[case]
    err = _tune(tmp_path, _params(params), capsys)
    assert name in err and str(tmp_path / "space.yaml") in err, err
    assert re.search(r"must be (an integer|a number)", err), err


def test_a_train_config_out_of_range_is_refused(tmp_path, capsys):
    from ucpr_gym.cli.train import main

    config = tmp_path / "ppo.yaml"
    config.write_text(BASE.replace("n_epochs: 1", "n_epochs: -2"))
    argv = ["--env", "UCPR-v0", "--algo", "ppo", "--config", str(config), "-f",
            str(tmp_path / "runs"), "--eval-freq", "0", "--no-progress"]  # fmt: skip
    err = exit2(main, argv, capsys)
    assert "n_epochs must be an integer >= 1, got -2" in err
    assert not (tmp_path / "runs").exists()


def test_no_module_reads_or_writes_yaml_past_config_io():
    """Only ``config_io`` calls PyYAML: every other module reads with its hardened loader and
    writes with its alias-free dumper."""
    pattern = re.compile(r"\byaml\.(safe_load|load|full_load|unsafe_load|safe_dump|dump)\b")
    offenders = [
        f"{p.relative_to(PACKAGE)}:{n}"
        for p in sorted(PACKAGE.rglob("*.py"))
        if p.name != "config_io.py"
        for n, line in enumerate(p.read_text().splitlines(), 1)
        if pattern.search(line)
    ]
    assert offenders == []


def test_a_trials_config_yml_alias_bomb_is_refused_fast(tmp_path, monkeypatch):
    """A trial reads its run's config.yml (n_timesteps_trained) with the hardened loader."""
    (tmp_path / "base.yaml").write_text(BASE)
    (tmp_path / "space.yaml").write_text(SPACE)
    space = load_space(tmp_path / "space.yaml", "UCPR-v0", "ppo")
    run = tmp_path / "run"

    def fake_train(*args, **kwargs):
        run.mkdir()
        (run / "config.yml").write_text(BOMB + "\nn_timesteps_trained: *a8\n")
        return run

    monkeypatch.setattr(tune_trial, "train", fake_train)
    trial = optuna.create_study().ask()
    t0 = time.process_time()
    with pytest.raises(ConfigError, match=r"config\.yml: invalid YAML.*aliases are not allowed"):
        tune_trial.run_trial(trial, space, 64, tmp_path / "trials")
    assert time.process_time() - t0 < 5.0
