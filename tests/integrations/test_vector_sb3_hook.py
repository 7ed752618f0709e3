"""``ucpr train --vec-env native`` and ``ucpr evaluate --backend batched``.

The hook, tested apart from any batched physics: the tests replace ``UCPR-v0``'s own
``vector_entry_point`` (its batched backend, ``UcprTrackingVectorEnv``) by one that returns a
``SyncVectorEnv`` of the PyBullet env, a legitimate vector entry point with exactly the batched
env's contract (``autoreset_mode`` keyword, Gymnasium's NEXT_STEP by default, so the callers
must ask for SAME_STEP), so a run on it must equal a DummyVecEnv run step for step.
"""

from __future__ import annotations

import dataclasses

import gymnasium as gym
import numpy as np
import pytest
import yaml
from gymnasium.vector import AutoresetMode, SyncVectorEnv

pytest.importorskip("stable_baselines3")

from agents import evaluate as ev
from agents import train as tr
from tests.cli_checks import exit2 as _exit2  # noqa: E402
from tests.vector_equivalence import assert_episode_rows_close  # noqa: E402
from ucpr_gym.training.sb3.native_vec import (  # noqa: E402
    BatchedEnvView,
    default_vec_env,
    has_native_backend,
)
from ucpr_gym.training.sb3.vec_envs import make_native_vec_env  # noqa: E402

FAST_ENV = {"speed": 16.0, "control_hz": 10}  # 50-step episodes
PPO_TINY = {
    "n_timesteps": 128,
    "policy": "MlpPolicy",
    "n_envs": 2,
    "normalize": {"norm_obs": True, "norm_reward": True},
    "n_steps": 64,
    "batch_size": 64,
    "n_epochs": 1,
    "policy_kwargs": {"net_arch": [16, 16]},
}


def _sync_entry_point(
    num_envs: int = 1,
    max_episode_steps: int | None = None,
    autoreset_mode: AutoresetMode = AutoresetMode.NEXT_STEP,
    **kwargs,
):
    return SyncVectorEnv(
        [
            lambda: gym.make("UCPR-v0", max_episode_steps=max_episode_steps, **kwargs)
            for _ in range(num_envs)
        ],
        autoreset_mode=autoreset_mode,
    )


@pytest.fixture
def native_ucpr(monkeypatch):
    spec = gym.spec("UCPR-v0")
    patched = dataclasses.replace(spec, vector_entry_point=_sync_entry_point)
    monkeypatch.setitem(gym.registry, "UCPR-v0", patched)
    return "UCPR-v0"


def _config(tmp_path):
    path = tmp_path / "ppo.yaml"
    path.write_text(yaml.safe_dump({"UCPR-v0": PPO_TINY}))
    return path


def _train_tiny(tmp_path, **kwargs):
    """``agents.train.train`` of the tiny PPO on the fast ``UCPR-v0``; returns the run folder."""
    return tr.train(
        "UCPR-v0",
        "ppo",
        _config(tmp_path),
        log_folder=tmp_path / "runs",
        env_kwargs=FAST_ENV,
        progress_bar=False,
        **kwargs,
    )


def test_default_vec_env_follows_the_vector_entry_point(native_ucpr):
    assert has_native_backend("UCPR-v0") and default_vec_env("UCPR-v0") == "native"
    assert default_vec_env("UCPR-v0", residual_on="pid") == "native"  # batched controllers
    assert not has_native_backend("No-Such-Env-v0")


def test_native_vec_env_equals_dummy_vec_env(native_ucpr):
    from stable_baselines3.common.env_util import make_vec_env

    from ucpr_gym.training.sb3.environments import make_env_fn

    native = make_native_vec_env("UCPR-v0", 2, 5, FAST_ENV)
    dummy = make_vec_env(lambda: make_env_fn("UCPR-v0", FAST_ENV), n_envs=2, seed=5)
    np.testing.assert_array_equal(native.reset(), dummy.reset())
    rng = np.random.default_rng(0)
    for _ in range(60):
        act = rng.uniform(-1, 1, (2, 3)).astype(np.float32)
        (oa, ra, da, ia), (od, rd, dd, id_) = native.step(act), dummy.step(act)
        np.testing.assert_array_equal(oa, od)
        np.testing.assert_array_equal(ra, rd)
        np.testing.assert_array_equal(da, dd)
        for a, d in zip(ia, id_, strict=True):
            assert ("episode" in a) == ("episode" in d)
            if "episode" in d:  # VecMonitor sums float32 rewards, Monitor Python floats
                assert a["episode"]["l"] == d["episode"]["l"]
                assert a["episode"]["r"] == pytest.approx(d["episode"]["r"], rel=1e-6)
            assert a.get("is_success") == d.get("is_success")
    native.close()
    dummy.close()


def test_train_native_by_default_and_evaluate_on_both_backends(native_ucpr, tmp_path):
    run = _train_tiny(tmp_path, eval_freq=64, eval_episodes=1)
    cfg = yaml.safe_load((run / "config.yml").read_text())
    assert cfg["vec_env"] == "native"
    for name in ("model.zip", "vecnormalize.pkl", "evaluations.npz", "best_model.zip"):
        assert (run / name).is_file(), name
    assert (run / "monitor" / "native.monitor.csv").is_file()
    tables = {}
    for backend in ("pybullet", "batched"):
        out = tmp_path / backend
        argv = ["--env", "UCPR-v0", "--model", str(run), "--episodes", "2", "--out", str(out)]
        assert ev.main([*argv, "--backend", backend, "--baselines", "none"]) == 0
        tables[backend] = (out / "results.csv").read_text()
    assert tables["pybullet"] == tables["batched"]  # the same episodes, metric for metric


def test_cli_vec_env_native_and_help(native_ucpr, tmp_path, capsys):
    argv = ["--env", "UCPR-v0", "--algo", "ppo", "--config", str(_config(tmp_path))]
    argv += ["-f", str(tmp_path / "runs"), "--vec-env", "native", "--eval-freq", "0"]
    assert tr.main([*argv, "--no-progress", "--env-kwargs", "speed=16", "control_hz=10"]) == 0
    cfg = yaml.safe_load(next((tmp_path / "runs").rglob("config.yml")).read_text())
    assert cfg["vec_env"] == "native"
    capsys.readouterr()
    with pytest.raises(SystemExit) as exc:
        tr.main(["--help"])
    assert exc.value.code == 0
    assert "native where the env id has a batched backend" in " ".join(
        capsys.readouterr().out.split()
    )


def test_batched_view_matches_the_single_env(native_ucpr):
    view, env = BatchedEnvView("UCPR-v0", FAST_ENV), gym.make("UCPR-v0", **FAST_ENV)
    assert view.observation_space == env.observation_space
    for seed in (0, 1):
        (ov, iv), (oe, ie) = view.reset(seed=seed), env.reset(seed=seed)
        np.testing.assert_array_equal(ov, oe)
        done = False
        while not done:
            a = np.full(3, 0.9, np.float32)
            (ov, rv, tv, trv, iv), (oe, re, te, tre, ie) = view.step(a), env.step(a)
            np.testing.assert_array_equal(ov, oe)
            assert (rv, tv, trv, iv["tracking_error_m"]) == (re, te, tre, ie["tracking_error_m"])
            done = te or tre
    view.close()
    env.close()


def test_native_bad_input(native_ucpr, tmp_path, capsys):
    base = ["--env", "UCPR-v0", "--algo", "ppo", "-f", str(tmp_path), "--vec-env", "native"]
    assert "speed must be" in _exit2(tr.main, [*base, "--env-kwargs", "speed=-1"], capsys)
    assert not (tmp_path / "ppo").exists()
    argv = ["--env", "UCPR-v0", "--model", "x", "--out", str(tmp_path / "e"), "--backend"]
    err = _exit2(ev.main, [*argv, "batched", "--baselines", "pid"], capsys)
    assert "scripted baselines need pybullet" in err
    assert not (tmp_path / "e").exists()


def test_without_a_vector_entry_point_native_is_refused(tmp_path, capsys, monkeypatch):
    spec = gym.spec("UCPR-v0")
    monkeypatch.setitem(gym.registry, "UCPR-v0", dataclasses.replace(spec, vector_entry_point=None))
    assert default_vec_env("UCPR-v0") == "dummy"
    argv = ["--env", "UCPR-v0", "--algo", "ppo", "-f", str(tmp_path), "--vec-env", "native"]
    assert "no batched backend" in _exit2(tr.main, argv, capsys)
    assert not (tmp_path / "ppo").exists()
    out = tmp_path / "e"
    argv = ["--env", "UCPR-v0", "--model", "x", "--out", str(out), "--backend", "batched"]
    assert "no batched backend" in _exit2(ev.main, argv, capsys)
    assert not out.exists()


def test_native_vec_env_class_for_make_vec_env(native_ucpr):
    """The rl-zoo3 hook: ``make_vec_env(..., vec_env_cls=NativeVecEnv)`` steps the batched env."""
    from stable_baselines3.common.env_util import make_vec_env

    from ucpr_gym.integrations.sb3.adapter import NativeVecEnv, SB3VecEnvAdapter

    def make():
        return gym.make("UCPR-v0", **FAST_ENV)

    native = make_vec_env(make, n_envs=3, seed=4, vec_env_cls=NativeVecEnv)
    dummy = make_vec_env(make, n_envs=3, seed=4)
    assert isinstance(native.venv, SB3VecEnvAdapter) and native.num_envs == 3
    assert native.get_attr("episode_steps") == [50, 50, 50]  # FAST_ENV reached the sub-envs
    np.testing.assert_array_equal(native.reset(), dummy.reset())
    act = np.random.default_rng(1).uniform(-1, 1, (40, 3, 3)).astype(np.float32)
    for a in act:
        (oa, ra, da, _), (od, rd, dd, _) = native.step(a), dummy.step(a)
        np.testing.assert_array_equal(oa, od)
        np.testing.assert_array_equal(ra, rd)
        np.testing.assert_array_equal(da, dd)
    native.close()
    dummy.close()
    with pytest.raises(ValueError, match="no vector_entry_point"):
        NativeVecEnv([lambda: gym.make("Pendulum-v1")])
    with pytest.raises(ValueError, match="needs AutoresetMode.SAME_STEP"):
        NativeVecEnv([lambda: gym.make("CartPole-v1")])  # its vector env autoresets next step


@pytest.mark.parametrize(
    "env_id",
    ["UCPR-v0", pytest.param("UCPR-Masts-v0", marks=pytest.mark.slow)],  # masts: ~30 s
)
def test_adapter_over_the_real_batched_env_equals_dummy_vec_env(env_id):
    """The registered batched backend through the adapter, against DummyVecEnv of PyBullet envs
    (to the backend's equivalence tolerance: obs 1e-5 absolute, rewards 1e-5 relative)."""
    if not has_native_backend(env_id):
        pytest.skip(f"{env_id} has no batched backend yet")
    from stable_baselines3.common.env_util import make_vec_env

    from ucpr_gym.training.sb3.environments import make_env_fn

    native = make_native_vec_env(env_id, 3, 11, FAST_ENV)
    dummy = make_vec_env(lambda: make_env_fn(env_id, FAST_ENV), n_envs=3, seed=11)
    np.testing.assert_allclose(native.reset(), dummy.reset(), atol=1e-5, rtol=0)
    rng = np.random.default_rng(4)
    n_done = 0
    shape = (3, *native.action_space.shape)
    for _ in range(120):
        act = rng.uniform(-1, 1, shape).astype(np.float32)
        (oa, ra, da, ia), (od, rd, dd, id_) = native.step(act), dummy.step(act)
        np.testing.assert_array_equal(da, dd)
        np.testing.assert_allclose(oa, od, atol=1e-5, rtol=0)
        np.testing.assert_allclose(ra, rd, rtol=1e-5, atol=1e-6)
        for a, d in zip(ia, id_, strict=True):
            assert set(a) == set(d), set(a) ^ set(d)
            assert a["TimeLimit.truncated"] == d["TimeLimit.truncated"]
            if "terminal_observation" in d:
                np.testing.assert_allclose(
                    a["terminal_observation"], d["terminal_observation"], atol=1e-5, rtol=0
                )
                assert a.get("is_success") == d.get("is_success")
        n_done += int(dd.sum())
    assert n_done > 3
    native.close()
    dummy.close()


def test_policy_trained_on_the_batched_env_scores_the_same_on_pybullet(tmp_path):
    if not has_native_backend("UCPR-v0"):
        pytest.skip("UCPR-v0 has no batched backend yet")
    run = _train_tiny(tmp_path, eval_freq=0)
    assert yaml.safe_load((run / "config.yml").read_text())["vec_env"] == "native"
    rows = {}
    for backend in ("pybullet", "batched"):
        out = tmp_path / backend
        argv = ["--env", "UCPR-v0", "--model", str(run), "--episodes", "2", "--out", str(out)]
        assert ev.main([*argv, "--backend", backend, "--baselines", "none"]) == 0
        rows[backend] = (out / "episodes.csv").read_text()
    assert_episode_rows_close(rows["pybullet"], rows["batched"])
