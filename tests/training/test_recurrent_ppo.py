"""``--algo recurrent_ppo`` (sb3-contrib's RecurrentPPO, an LSTM policy): training on the batched
backend with its evaluation callback, ``--resume``, the pickle-free model.zip, ``ucpr evaluate``
on both backends and the leaderboard, the LSTM state carried through an episode and reset at
the next, ``ucpr tune`` and the refusals (one line, nothing written)."""

from __future__ import annotations

import csv
from dataclasses import replace

import numpy as np
import pytest
import yaml

pytest.importorskip("stable_baselines3")
pytest.importorskip("sb3_contrib")

from sb3_contrib import RecurrentPPO  # noqa: E402
from stable_baselines3.common.vec_env import DummyVecEnv  # noqa: E402

from agents import evaluate as ev  # noqa: E402
from agents import train as tr  # noqa: E402
from tests.cli_checks import exit2  # noqa: E402
from tests.integrations.test_vector_sb3_hook import FAST_ENV, PPO_TINY  # noqa: E402
from tests.vector_equivalence import assert_episode_rows_close  # noqa: E402
from ucpr_gym.cli import main  # noqa: E402
from ucpr_gym.errors import CliError  # noqa: E402
from ucpr_gym.evaluation.leaderboard import PROTOCOLS  # noqa: E402
from ucpr_gym.evaluation.loop import run_episode  # noqa: E402
from ucpr_gym.training.sb3.environments import make_env_fn  # noqa: E402
from ucpr_gym.training.sb3.model_policy import SB3Policy  # noqa: E402
from ucpr_gym.training.sb3.model_zip import export_actor, load_model  # noqa: E402

TINY = {  # the tiny PPO of the batched-backend tests, with a small LSTM
    **PPO_TINY,
    "policy": "MlpLstmPolicy",
    "policy_kwargs": {"net_arch": [16], "lstm_hidden_size": 8},
}


def _config(tmp_path, env_id="UCPR-v0", **changes):
    path = tmp_path / f"rppo_{env_id}.yaml"
    path.write_text(yaml.safe_dump({env_id: {**TINY, **changes}}))
    return path


def _train(tmp_path, env_id="UCPR-v0", env_kwargs=FAST_ENV, changes=None, **kwargs):
    return tr.train(
        env_id,
        "recurrent_ppo",
        _config(tmp_path, env_id, **(changes or {})),
        log_folder=tmp_path / "runs",
        env_kwargs=env_kwargs,
        progress_bar=False,
        **kwargs,
    )


def _rows(run, env_id, tmp_path, *extra):
    rows = {}
    for backend in ("pybullet", "batched"):
        out = tmp_path / f"eval-{env_id}-{backend}"
        argv = ["--env", env_id, "--model", str(run), "--episodes", "2", "--out", str(out)]
        assert ev.main([*argv, "--backend", backend, "--baselines", "none", *extra]) == 0
        rows[backend] = (out / "episodes.csv").read_text()
    return rows


def test_train_resume_and_evaluate_on_both_backends(tmp_path):
    run = _train(tmp_path, eval_freq=64, eval_episodes=1)  # EvalCallback: predict with state
    cfg = yaml.safe_load((run / "config.yml").read_text())
    assert (cfg["algo"], cfg["framework"], cfg["vec_env"]) == ("recurrent_ppo", "sb3", "native")
    assert cfg["hyperparams"]["policy"] == "MlpLstmPolicy"
    assert (run / "evaluations.npz").is_file() and (run / "best_model.zip").is_file()
    model = load_model(RecurrentPPO, run / "model.zip", hyperparams=cfg["hyperparams"])
    assert model.policy.lstm_actor.hidden_size == 8  # loaded with nothing unpickled
    resumed = _train(tmp_path, eval_freq=0, resume=run)
    cfg2 = yaml.safe_load((resumed / "config.yml").read_text())
    assert cfg2["resumed_from"] == str(run / "model.zip") and cfg2["n_timesteps_trained"] == 128
    rows = _rows(resumed, "UCPR-v0", tmp_path, "--env-kwargs", "speed=16", "control_hz=10")
    assert len(rows["batched"].splitlines()) == 3 and "recurrent_ppo" in rows["batched"]
    assert_episode_rows_close(rows["pybullet"], rows["batched"])


def test_masts_v1_trains_on_its_batched_backend_and_evaluates_on_both(tmp_path):
    changes = {"n_timesteps": 64, "n_steps": 32, "batch_size": 32}
    run = _train(tmp_path, "UCPR-Masts-v1", None, changes, eval_freq=0)
    assert yaml.safe_load((run / "config.yml").read_text())["vec_env"] == "native"
    rows = _rows(run, "UCPR-Masts-v1", tmp_path)
    assert_episode_rows_close(rows["pybullet"], rows["batched"])


def test_seeds_and_the_leaderboard_row(tmp_path, capsys, monkeypatch):
    monkeypatch.setitem(PROTOCOLS, "UCPR-v0", replace(PROTOCOLS["UCPR-v0"], episodes=2))
    argv = ["train", "--env", "UCPR-v0", "--algo", "recurrent_ppo", "--config"]
    argv += [str(_config(tmp_path)), "--seeds", "0-4", "-f", str(tmp_path / "runs")]
    assert main([*argv, "--eval-freq", "0", "--no-progress"]) == 0
    runs = [str(tmp_path / "runs" / "recurrent_ppo" / f"UCPR-v0_{k}") for k in range(1, 6)]
    board = tmp_path / "leaderboard_UCPR-v0.csv"
    argv = ["evaluate", "--env", "UCPR-v0", "--episodes", "2", "--out", str(tmp_path / "e")]
    argv += ["--model", *runs, "--baselines", "none", "--backend", "batched", "--no-progress"]
    assert main([*argv, "--leaderboard", str(board), "--policy-name", "tiny LSTM"]) == 0
    with open(board, newline="") as fh:
        (row,) = list(csv.DictReader(fh))
    assert (row["policy"], row["algo"], row["n_seeds"], row["seeds"]) == (
        "tiny LSTM",
        "recurrent_ppo",
        "5",
        "0-4",
    )


class _Recording:
    """A policy whose actions of each episode are kept (``episodes``)."""

    def __init__(self, policy):
        self.policy, self.name, self.episodes = policy, policy.name, []

    def reset(self):
        self.policy.reset()
        self.episodes.append([])

    def act(self, obs, info):
        action = self.policy.act(obs, info)
        self.episodes[-1].append(np.array(action))
        return action


@pytest.fixture(scope="module")
def lstm_model():
    """An untrained RecurrentPPO (random LSTM weights: its actions depend on its state)."""
    venv = DummyVecEnv([lambda: make_env_fn("UCPR-v0", FAST_ENV)])
    kwargs = {"net_arch": [16], "lstm_hidden_size": 16, "log_std_init": -2.0}
    model = RecurrentPPO("MlpLstmPolicy", venv, n_steps=16, seed=3, policy_kwargs=kwargs)
    yield model
    venv.close()


def test_the_lstm_state_is_carried_through_an_episode(lstm_model):
    """SB3Policy's actions are predict's with the state it returned and episode_start at the
    first step (SB3's evaluate_policy convention), not those of a state reset at every step."""
    env = make_env_fn("UCPR-v0", FAST_ENV)
    policy = _Recording(SB3Policy("lstm", lstm_model))
    run_episode(env, policy, seed=7)
    obs, _ = env.reset(seed=7)
    state, start, carried, stateless = None, np.ones(1, bool), [], []
    for _ in policy.episodes[0]:
        action, state = lstm_model.predict(obs, state, start, deterministic=True)
        stateless.append(lstm_model.predict(obs, None, np.ones(1, bool), deterministic=True)[0])
        carried.append(action)
        start = np.zeros(1, bool)
        obs, *_ = env.step(action)
    env.close()
    np.testing.assert_array_equal(np.array(policy.episodes[0]), np.array(carried))
    assert not np.allclose(np.array(carried), np.array(stateless), atol=1e-5)


def test_the_lstm_state_starts_from_zeros_at_every_episode(lstm_model):
    """An episode's actions are the same whether it is the first one evaluated or follows
    another (the state of the previous episode does not leak into it)."""
    env = make_env_fn("UCPR-v0", FAST_ENV)
    policy = _Recording(SB3Policy("lstm", lstm_model))
    for seed in (1, 2, 1):
        run_episode(env, policy, seed=seed)
    env.close()
    first, other, again = (np.array(e) for e in policy.episodes)
    np.testing.assert_array_equal(first, again)
    assert not np.array_equal(first[: len(other)], other[: len(first)])


def test_the_actor_file_refuses_an_lstm_and_writes_nothing(tmp_path):
    run = _train(tmp_path, eval_freq=0)
    before = sorted(p.name for p in run.iterdir())
    with pytest.raises(CliError, match="recurrent .an LSTM") as err:
        export_actor(run, RecurrentPPO)
    assert "\n" not in str(err.value)
    assert sorted(p.name for p in run.iterdir()) == before  # no actor.json / actor.npz


BAD = {
    "sbx": (["--framework", "sbx"], {}, "--algo recurrent_ppo is not in --framework sbx"),
    "mlp policy": ([], {"policy": "MlpPolicy"}, "'MlpPolicy' is not a policy of recurrent_ppo"),
    "hidden size": (
        [],
        {"policy_kwargs": {"lstm_hidden_size": 0}},
        "policy_kwargs.lstm_hidden_size must be an integer >= 1 and <= 4096, got 0",
    ),
    "huge hidden size": (  # would allocate gigabytes before the first step
        [],
        {"policy_kwargs": {"lstm_hidden_size": 10**9}},
        "policy_kwargs.lstm_hidden_size must be an integer >= 1 and <= 4096, got 1000000000",
    ),
    "layers": (
        [],
        {"policy_kwargs": {"n_lstm_layers": 1.5}},
        "policy_kwargs.n_lstm_layers must be an integer >= 1 and <= 64, got 1.5",
    ),
    "switch": ([], {"policy_kwargs": {"shared_lstm": "yes"}}, "shared_lstm must be true or false"),
    "both lstms": (
        [],
        {"policy_kwargs": {"shared_lstm": True}},
        "shared_lstm: true needs enable_critic_lstm: false",
    ),
}


@pytest.mark.parametrize("why", sorted(BAD))
def test_bad_input_is_one_line_and_writes_nothing(why, tmp_path, capsys):
    extra, changes, message = BAD[why]
    argv = ["--env", "UCPR-v0", "--algo", "recurrent_ppo", "-f", str(tmp_path / "runs")]
    argv += ["--config", str(_config(tmp_path, **changes)), "--no-progress", *extra]
    assert message in exit2(tr.main, argv, capsys)
    assert not (tmp_path / "runs").exists()


def test_tune_runs_a_two_trial_study_of_a_recurrent_config(tmp_path, capsys):
    import optuna  # optional: optuna

    from ucpr_gym.cli.tune import main as tune_main
    from ucpr_gym.training.tune.storage import JOURNAL_NAME

    base = {**TINY, "n_timesteps": 64, "n_steps": 16, "batch_size": 32}
    base["env_kwargs"] = {"control_hz": 10}
    (tmp_path / "base.yaml").write_text(yaml.safe_dump({"UCPR-v0": base}))
    space = tmp_path / "space.yaml"
    space.write_text(
        "base: base.yaml\nvalidation: {seed: 5000, episodes: 1, evaluations: 1}\nparams:\n"
        "  learning_rate: {distribution: float, low: 1.0e-4, high: 1.0e-3, log: true}\n"
        "  policy_kwargs.lstm_hidden_size: {distribution: categorical, choices: [4, 8]}\n"
    )
    argv = ["--env", "UCPR-v0", "--algo", "recurrent_ppo", "-n", "64", "--space", str(space)]
    argv += ["-f", str(tmp_path / "runs"), "--n-trials", "2", "--pruner", "none"]
    assert tune_main([*argv, "--n-startup-trials", "1", "--no-progress"]) == 0, capsys.readouterr()
    folder = tmp_path / "runs" / "tune" / "recurrent_ppo-UCPR-v0"
    storage = optuna.storages.journal.JournalStorage(
        optuna.storages.journal.JournalFileBackend(str(folder / JOURNAL_NAME))
    )
    study = optuna.load_study(study_name="recurrent_ppo-UCPR-v0", storage=storage)
    trials = study.get_trials()
    assert [t.state.name for t in trials] == ["COMPLETE", "COMPLETE"]
    for t in trials:
        cfg = yaml.safe_load((tmp_path / t.user_attrs["run"] / "config.yml").read_text())
        hidden = cfg["hyperparams"]["policy_kwargs"]["lstm_hidden_size"]
        assert (
            cfg["algo"] == "recurrent_ppo" and hidden == t.params["policy_kwargs.lstm_hidden_size"]
        )


def test_shipped_configs_and_spaces_load():
    from pathlib import Path

    from ucpr_gym.training.sb3.factory import default_config_path, load_hyperparams
    from ucpr_gym.training.tune.space import default_space_path, load_space

    for env_id in ("UCPR-v0", "UCPR-Masts-v1"):
        _, hyper = load_hyperparams(
            default_config_path("recurrent_ppo", env_id), "recurrent_ppo", env_id
        )
        assert (
            hyper["policy"] == "MlpLstmPolicy" and hyper["policy_kwargs"]["lstm_hidden_size"] == 64
        )
        space = load_space(
            Path(default_space_path("recurrent_ppo", env_id)), env_id, "recurrent_ppo"
        )
        names = {p.name for p in space.params}
        assert "policy_kwargs.lstm_hidden_size" in names
    assert (
        load_space(
            default_space_path("recurrent_ppo", "UCPR-Masts-v1"), "UCPR-Masts-v1", "recurrent_ppo"
        ).objective
        == "success"
    )
