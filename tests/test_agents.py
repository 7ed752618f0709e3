"""agents.train / agents.evaluate with tiny budgets into tmp_path, and their bad input."""

from __future__ import annotations

import numpy as np
import pytest
import yaml
from cli_checks import exit2 as _exit2

from agents import evaluate as ev
from agents import train as tr
from agents.common import load_hyperparams, make_env_fn

TINY = {
    "ppo": {
        "n_timesteps": 128,
        "policy": "MlpPolicy",
        "n_envs": 2,
        "normalize": {"norm_obs": True, "norm_reward": True},
        "n_steps": 64,
        "batch_size": 64,
        "n_epochs": 1,
        "learning_rate": "lin_3e-4",
        "policy_kwargs": {"net_arch": [16, 16], "activation_fn": "tanh", "log_std_init": -2.0},
    },
    "sac": {
        "n_timesteps": 256,
        "policy": "MlpPolicy",
        "normalize": True,
        "learning_starts": 64,
        "batch_size": 32,
        "buffer_size": 1000,
        "policy_kwargs": {"net_arch": [16, 16]},
    },
    "tqc": {
        "n_timesteps": 256,
        "policy": "MlpPolicy",
        "learning_starts": 64,
        "batch_size": 32,
        "buffer_size": 1000,
        "top_quantiles_to_drop_per_net": 2,
        "policy_kwargs": {"net_arch": [16, 16], "n_critics": 2, "n_quantiles": 5},
    },
    "td3": {
        "n_timesteps": 256,
        "policy": "MlpPolicy",
        "learning_starts": 64,
        "batch_size": 32,
        "buffer_size": 1000,
        "noise_type": "normal",
        "noise_std": 0.1,
        "policy_kwargs": {"net_arch": [16, 16]},
    },
}
FAST_ENV = {"speed": 16.0}  # 250-step episodes


def _config(tmp_path, algo, **extra):
    path = tmp_path / f"{algo}.yaml"
    path.write_text(yaml.safe_dump({"UCPR-v0": {**TINY[algo], **extra}}))
    return path


@pytest.mark.parametrize("algo", ["ppo", "sac", "td3", "tqc"])
def test_train_writes_run_folder(tmp_path, algo):
    if algo == "tqc":
        pytest.importorskip("sb3_contrib")
    run = tr.train(
        "UCPR-v0",
        algo,
        _config(tmp_path, algo),
        log_folder=tmp_path / "runs",
        env_kwargs=FAST_ENV,
        eval_freq=128,
        eval_episodes=1,
        progress_bar=False,
    )
    assert run == tmp_path / "runs" / algo / "UCPR-v0_1"
    for name in ("model.zip", "config.yml", "command.txt", "evaluations.npz", "best_model.zip"):
        assert (run / name).is_file(), name
    assert list((run / "monitor").glob("*.monitor.csv"))
    assert any((run / "tb").rglob("events.out.tfevents.*"))
    cfg = yaml.safe_load((run / "config.yml").read_text())
    assert cfg["env_kwargs"] == FAST_ENV and cfg["algo"] == algo
    assert (run / "vecnormalize.pkl").is_file() == (algo not in ("td3", "tqc"))


def test_resume_continues_and_reload_predicts_equal(tmp_path):
    from stable_baselines3 import PPO

    cfg = _config(tmp_path, "ppo")
    first = tr.train(
        "UCPR-v0",
        "ppo",
        cfg,
        log_folder=tmp_path / "runs",
        env_kwargs=FAST_ENV,
        eval_freq=0,
        progress_bar=False,
    )
    second = tr.train(
        "UCPR-v0",
        "ppo",
        cfg,
        log_folder=tmp_path / "runs",
        env_kwargs=FAST_ENV,
        eval_freq=0,
        progress_bar=False,
        resume=first,
    )
    assert PPO.load(first / "model.zip").num_timesteps == 128
    assert PPO.load(second / "model.zip").num_timesteps == 256
    env = make_env_fn("UCPR-v0", FAST_ENV)
    pol_a, _ = ev.load_model_policy(second, env)
    pol_b, _ = ev.load_model_policy(second / "model.zip", env)
    obs, _ = env.reset(seed=3)
    np.testing.assert_array_equal(pol_a.act(obs, {}), pol_b.act(obs, {}))
    assert not np.array_equal(pol_a.normalize(obs), obs)  # VecNormalize statistics applied
    env.close()


def test_resume_check_reads_the_pid_alias_as_integral(tmp_path):
    """A run recorded as a residual on ``pid`` (the old name) resumes under a config naming
    ``integral``, the same controller; a config naming another controller is refused."""
    from ucpr_gym.cli.command import CliError
    from ucpr_gym.training.sb3.run import _resolve_resume

    run = tmp_path / "run"
    run.mkdir()
    (run / "model.zip").write_bytes(b"")
    (run / "config.yml").write_text(yaml.safe_dump({"algo": "ppo", "residual_on": "pid"}))
    with pytest.warns(DeprecationWarning, match="'integral'"):
        model, _ = _resolve_resume(run, "ppo", False, residual_on="integral")
    assert model == run / "model.zip"
    with pytest.warns(DeprecationWarning, match="'integral'"):
        with pytest.raises(CliError, match="residual_on='pid'.*residual_on='cascade'"):
            _resolve_resume(run, "ppo", False, residual_on="cascade")
    with pytest.warns(DeprecationWarning, match="'integral'"):
        with pytest.raises(CliError, match="frame_stack=1.*frame_stack=4"):
            _resolve_resume(run, "ppo", False, residual_on="pid", frame_stack=4)


def test_evaluate_model_and_baselines(tmp_path, capsys):
    run = tr.train(
        "UCPR-v0",
        "ppo",
        _config(tmp_path, "ppo"),
        log_folder=tmp_path / "runs",
        env_kwargs=FAST_ENV,
        eval_freq=64,
        eval_episodes=1,
        progress_bar=False,
    )
    out = tmp_path / "eval"
    assert (
        ev.main(
            [
                "--env",
                "UCPR-v0",
                "--model",
                str(run),
                "--model",
                str(run / "best_model.zip"),
                "--model",
                str(run),
                "--episodes",
                "2",
                "--out",
                str(out),
            ]
        )
        == 0
    )
    table = (out / "results.md").read_text()
    from ucpr_gym.training.evaluate.models import BASELINE_NAMES

    models = ("ppo:UCPR-v0_1", "ppo:UCPR-v0_1/best_model", "ppo:UCPR-v0_1#2")
    for name in (*models, *BASELINE_NAMES["UCPR-v0"]):
        assert f"| {name} | 2 |" in table
    for png in ("learning_curve", "tracking_error", "cables", "path_3d"):
        assert (out / f"{png}.png").read_bytes()[:4] == b"\x89PNG"
    rows = (out / "results.csv").read_text().splitlines()
    assert len(rows) == 1 + len(models) + len(BASELINE_NAMES["UCPR-v0"])
    assert rows[0].startswith("policy,episodes,")
    assert "results:" in capsys.readouterr().out


@pytest.mark.parametrize(
    ("argv", "match"),
    [
        (["--env", "UCPR-v0", "--algo", "ppx"], "did you mean 'ppo'"),
        (["--env", "UCPR-v1", "--algo", "ppo"], "did you mean 'UCPR-v0'"),
        (["--env", "UCPR-v0", "--algo", "ppo", "-n", "0"], "expected an integer > 0"),
        (["--env", "UCPR-v0", "--algo", "ppo", "--config", "/nonexistent.yaml"], "does not exist"),
        (["--env", "UCPR-v0", "--algo", "ppo", "--env-kwargs", "speed"], "key=value"),
        (["--env", "UCPR-v0", "--algo", "ppo", "--env-kwargs", "speed=-1"], "speed must be"),
        (["--env", "UCPR-v0", "--algo", "ppo", "--resume", "/nonexistent"], "no model"),
    ],
)
def test_train_bad_input(tmp_path, capsys, argv, match):
    err = _exit2(tr.main, [*argv, "-f", str(tmp_path)], capsys)
    assert match in err
    assert not (tmp_path / "ppo").exists() or not any((tmp_path / "ppo").iterdir())


def test_unknown_config_key(tmp_path, capsys):
    cfg = _config(tmp_path, "ppo", n_stepz=5)
    with pytest.raises(ValueError, match=r"unknown key\(s\) \['n_stepz'\] for ppo"):
        load_hyperparams(cfg, "ppo", "UCPR-v0")


@pytest.mark.parametrize(
    ("argv", "match"),
    [
        (["--env", "UCPR-v0", "--model", "/nonexistent", "--out", "X"], "no model"),
        (["--env", "UCPR-v0", "--baselines", "pidd", "--out", "X"], "unknown ['pidd']"),
        (["--env", "UCPR-v0", "--baselines", "none", "--out", "X"], "nothing to evaluate"),
        (["--env", "UCPR-v0", "--episodes", "0", "--out", "X"], "--episodes must be > 0"),
    ],
)
def test_evaluate_bad_input(tmp_path, capsys, argv, match):
    argv = [a.replace("X", str(tmp_path / "out")) for a in argv]
    assert match in _exit2(ev.main, argv, capsys)


def test_evaluate_rejects_model_with_other_spaces(tmp_path, capsys):
    run = tr.train(
        "UCPR-v0",
        "ppo",
        _config(tmp_path, "ppo"),
        log_folder=tmp_path / "runs",
        env_kwargs=FAST_ENV,
        eval_freq=0,
        progress_bar=False,
    )
    err = _exit2(
        ev.main,
        [
            "--env",
            "UCPR-v0",
            "--model",
            str(run),
            "--env-kwargs",
            "speed=16",
            "lookahead_s=[0.1]",
            "--out",
            str(tmp_path / "o"),
        ],
        capsys,
    )
    assert "trained on spaces" in err


def test_residual_on_pid_trains_and_evaluates_as_pid_plus_model(tmp_path):
    with pytest.warns(DeprecationWarning, match="'integral'"):
        run = tr.train(
            "UCPR-v0",
            "ppo",
            _config(tmp_path, "ppo", residual_on="pid"),
            log_folder=tmp_path / "runs",
            env_kwargs=FAST_ENV,
            eval_freq=0,
            progress_bar=False,
        )
    assert yaml.safe_load((run / "config.yml").read_text())["residual_on"] == "pid"
    env = make_env_fn("UCPR-v0", FAST_ENV)
    with pytest.warns(DeprecationWarning, match="'integral'"):
        policy, _ = ev.load_model_policy(run, env)
    assert policy.name.startswith("ppo+pid:") and policy.base is not None
    env.close()
    with pytest.raises(ValueError, match="residual_on must be one of"):
        load_hyperparams(_config(tmp_path, "ppo", residual_on="lqr"), "ppo", "UCPR-v0")


def test_evaluate_masts_baselines_bind_to_their_env(tmp_path):
    out = tmp_path / "masts"
    assert (
        ev.main(
            [
                "--env",
                "UCPR-Masts-v0",
                "--episodes",
                "1",
                "--out",
                str(out),
                "--env-kwargs",
                "speed=8",
            ]
        )
        == 0
    )
    table = (out / "results.md").read_text()
    assert "| fixed_masts | 1 |" in table and "| mast_planner | 1 |" in table
    assert (out / "tracking_error.png").is_file() and (out / "path_3d.png").is_file()
