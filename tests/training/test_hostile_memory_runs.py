"""Bounded memory on crafted run folders: a vecnormalize.pkl that calls Box/RunningMeanStd or
names a huge array is refused before it allocates; a config.yml with an alias bomb is refused by
the hardened loader; the files the package writes have no aliases to refuse."""

from __future__ import annotations

import pickle

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from gymnasium.spaces import Box  # noqa: E402
from stable_baselines3.common.running_mean_std import RunningMeanStd  # noqa: E402

from tests.cli_checks import peak_traced_bytes  # noqa: E402
from ucpr_gym import checks  # noqa: E402
from ucpr_gym.cli import main  # noqa: E402
from ucpr_gym.config_io import dump_yaml, load_yaml  # noqa: E402
from ucpr_gym.errors import CliError  # noqa: E402
from ucpr_gym.training.sb3.factory import parse_env_kwargs  # noqa: E402
from ucpr_gym.training.sb3.normalization import read_normalization  # noqa: E402


class _Call:
    """Pickles as a call ``fn(*args)`` (a REDUCE), as a crafted file would."""

    def __init__(self, fn, args):
        self.fn, self.args = fn, args

    def __reduce__(self):
        return self.fn, self.args


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (_Call(Box, (0.0, 1.0, (20_000_000,))), r"calls Box\(\.\.\.\)"),  # 160 MB unbounded
        (_Call(RunningMeanStd, (1e-4, (10_000_000,))), r"calls RunningMeanStd"),  # 160 MB
        (_Call(np.ndarray, ((20_000_000,), "f8")), "larger than 16777216 bytes"),
        (_Call(np.dtype, (("f8", (20_000_000,)),)), "a dtype of 160000000 bytes"),
    ],
)
def test_a_crafted_pickle_is_refused_before_it_allocates(tmp_path, call, match):
    data = pickle.dumps(call, protocol=4)
    assert len(data) < 128
    (tmp_path / "vecnormalize.pkl").write_bytes(data)

    def read():
        with pytest.raises(CliError, match=match):
            read_normalization(tmp_path)

    read()  # imports done
    assert peak_traced_bytes(read) < 2_000_000  # measured ~0.1 MB


def _bomb(levels: int = 9) -> str:
    lines = ["algo: ppo", "env: UCPR-v0", "env_kwargs:", "  a0: &a0 [1, 1, 1, 1, 1, 1, 1, 1, 1]"]
    for k in range(1, levels):
        lines.append(f"  a{k}: &a{k} [" + ", ".join([f"*a{k - 1}"] * 9) + "]")
    return "\n".join(lines) + "\n"


def test_an_alias_bomb_in_a_run_config_is_refused_in_one_line(tmp_path, capsys):
    run = tmp_path / "run"
    run.mkdir()
    (run / "model.zip").write_bytes(b"PK")  # never opened: the config is read first
    (run / "config.yml").write_text(_bomb())
    argv = ["evaluate", "--env", "UCPR-v0", "--model", str(run), "--out", str(tmp_path / "o")]
    assert main(argv) == 2  # warm-up: imports
    capsys.readouterr()
    peak = peak_traced_bytes(lambda: main(argv))
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "aliases are not allowed" in err
    assert str(run / "config.yml") in err
    assert peak < 5_000_000, peak  # measured ~0.3 MB
    assert not (tmp_path / "o").exists()


def test_env_kwargs_on_the_command_line_use_the_hardened_loader():
    assert parse_env_kwargs(["speed=4", "x=[1, 2]"]) == {"speed": 4, "x": [1, 2]}
    with pytest.raises(CliError, match=r"--env-kwargs x: invalid YAML.*aliases are not allowed"):
        parse_env_kwargs(["x=[&a [1], *a]"])


def test_written_configs_have_no_aliases_and_read_back(tmp_path):
    shared = [1, 2]
    text = dump_yaml({"env_kwargs": {"a": shared}, "hyperparams": {"a": shared}})
    assert "&" not in text and "*" not in text
    (tmp_path / "config.yml").write_text(text)
    assert load_yaml(tmp_path / "config.yml") == {
        "env_kwargs": {"a": [1, 2]},
        "hyperparams": {"a": [1, 2]},
    }


@pytest.mark.parametrize(("vec_env", "per_env"), [("native", 160_000), ("dummy", 32_000_000)])
def test_n_envs_above_the_memory_is_refused_naming_the_bound(
    tmp_path, capsys, monkeypatch, vec_env, per_env
):
    monkeypatch.setattr(checks, "available_memory_bytes", lambda: 10_000_000_000)
    limit = 5_000_000_000 // per_env
    argv = ["train", "--env", "UCPR-v0", "--algo", "ppo", "-f", str(tmp_path / "runs")]
    argv += ["--vec-env", vec_env, "--n-envs", str(limit + 1)]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert f"--n-envs={limit + 1:,} needs" in err and f"--n-envs <= {limit:,}" in err
    assert not (tmp_path / "runs").exists()
