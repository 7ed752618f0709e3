"""The scripted UCPR-v0 controllers on a batch, and residuals on them on the batched backend."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

import ucpr_gym  # noqa: F401
from ucpr_gym.baselines import (
    CalibratingCascade,
    CascadeController,
    FeedbackController,
    ZeroCorrection,
)
from ucpr_gym.envs.vector_residual import ResidualOnBatchedController


def _cascade_cold(env):
    with pytest.warns(DeprecationWarning, match="warm_start=False"):
        return CascadeController.for_env(env, warm_start=False)


FAST = {"speed": 16.0, "control_hz": 10, "planner": "random"}  # 50-step episodes
SEEDS = [3, 8, 21]
CONTROLLERS = {
    "zero": lambda env: ZeroCorrection(num_envs=getattr(env.unwrapped, "num_envs", 1)),
    "integral": FeedbackController.for_env,
    "cascade": CascadeController.for_env,
    "cascade_cold": lambda env: _cascade_cold(env),
    "calibrating_cascade": CalibratingCascade.for_env,
}


def _vec(n: int, limit: int = 23):
    return gym.make_vec(
        "UCPR-v0",
        num_envs=n,
        vectorization_mode="vector_entry_point",
        max_episode_steps=limit,
        autoreset_mode=AutoresetMode.SAME_STEP,  # the loop resets the controller rows that ended
        **FAST,
    )


def _row(infos: dict, i: int) -> dict:
    return {k: v[i] for k, v in infos.items() if isinstance(v, np.ndarray) and v.dtype != object}


@pytest.mark.parametrize("name", sorted(CONTROLLERS))
def test_batched_controller_equals_one_controller_per_env(name):
    """N rows on the N-robot batched env act as N one-row controllers on N one-robot batched
    envs, step for step, across autoresets (time limit 23 steps, 60 steps run)."""
    n = len(SEEDS)
    venv = _vec(n)
    batch = CONTROLLERS[name](venv)
    assert batch.num_envs == n
    singles = [_vec(1) for _ in SEEDS]
    probe = gym.make("UCPR-v0", **FAST)  # closed at once: the controllers keep its settings
    ctrls = [CONTROLLERS[name](probe) for _ in SEEDS]
    probe.close()
    obs, infos = venv.reset(seed=SEEDS)
    batch.reset()
    one = [s.reset(seed=seed) for s, seed in zip(singles, SEEDS, strict=True)]
    for c in ctrls:
        c.reset()
    ends = 0
    for _ in range(60):
        actions = batch.act_batch(obs, infos)
        assert actions.shape == (n, 3) and actions.dtype == np.float32
        expected = np.stack([c.act(o[0], _row(i, 0)) for c, (o, i) in zip(ctrls, one, strict=True)])
        np.testing.assert_allclose(actions, expected, rtol=0, atol=1e-9)
        obs, _, term, trunc, infos = venv.step(actions)
        ended = term | trunc
        batch.reset(ended)
        ends += int(ended.sum())
        for j, (s, c) in enumerate(zip(singles, ctrls, strict=True)):
            o, _, t1, t2, i = s.step(expected[j][None])
            assert (t1[0] or t2[0]) == ended[j]
            if t1[0] or t2[0]:
                c.reset()
            one[j] = (o, i)
    assert ends >= n  # every sub-env was reset at least once
    for env in (venv, *singles):
        env.close()


def test_one_row_controller_refuses_a_batch_and_bad_rows():
    ctrl = FeedbackController(dt_s=0.02, max_correction_m=0.01, max_rate_m_s=0.01, num_envs=2)
    with pytest.raises(ValueError, match="act\\(\\) is for one env"):
        ctrl.act(None, {"measured_error_m": np.zeros(3), "correction_m": np.zeros(3)})
    for bad in (0, 1.5, True):
        with pytest.raises(ValueError, match="num_envs must be an int >= 1"):
            FeedbackController(dt_s=0.02, max_correction_m=0.01, max_rate_m_s=0.01, num_envs=bad)


def test_reset_mask_restarts_only_those_rows():
    venv = _vec(2)
    ctrl = CascadeController.for_env(venv)
    obs, infos = venv.reset(seed=[1, 2])
    for _ in range(5):
        obs, _, _, _, infos = venv.step(ctrl.act_batch(obs, infos))
    kept = ctrl._integral[1].copy(), ctrl._winch[1].copy()
    ctrl.reset(np.array([True, False]))
    assert not ctrl._integral[0].any() and not ctrl._winch[0].any() and ctrl._fresh[0]
    np.testing.assert_array_equal(ctrl._integral[1], kept[0])
    np.testing.assert_array_equal(ctrl._winch[1], kept[1])
    assert not ctrl._fresh[1]
    venv.close()


def test_residual_zero_action_is_the_batched_controller():
    """Zero residual actions on the wrapped batched env give the batched cascade's episodes;
    ``controller_action`` is the cascade's action."""
    n = 2
    plain, wrapped = _vec(n), ResidualOnBatchedController(_vec(n), CascadeController.for_env)
    ctrl = CascadeController.for_env(plain)
    obs, infos = plain.reset(seed=5)
    ctrl.reset()
    obs_w, _ = wrapped.reset(seed=5)
    np.testing.assert_array_equal(obs, obs_w)
    for _ in range(40):
        a = ctrl.act_batch(obs, infos)
        obs, r, term, trunc, infos = plain.step(a)
        ctrl.reset(term | trunc)
        obs_w, r_w, term_w, trunc_w, infos_w = wrapped.step(np.zeros((n, 3), np.float32))
        np.testing.assert_array_equal(infos_w["controller_action"], a)
        np.testing.assert_array_equal(obs, obs_w)
        np.testing.assert_array_equal(r, r_w)
        np.testing.assert_array_equal(term | trunc, term_w | trunc_w)
    wrapped.close()
    plain.close()


def test_residual_adds_the_scaled_agent_action_and_checks_input():
    wrapped = ResidualOnBatchedController(_vec(2), FeedbackController.for_env, scale=0.5)
    wrapped.reset(seed=0)
    agent = np.full((2, 3), 0.4, np.float32)
    _, _, _, _, infos = wrapped.step(agent)
    base = infos["controller_action"]
    applied = np.clip(base + 0.5 * agent, -1, 1)
    # the env's correction moved by the applied action times the rate step
    task = wrapped.unwrapped.task
    np.testing.assert_allclose(
        infos["correction_m"], task.next_correction(np.zeros((2, 3)), applied), atol=1e-12
    )
    with pytest.raises(ValueError, match="finite with shape"):
        wrapped.step(np.full((2, 3), np.nan, np.float32))
    with pytest.raises(ValueError, match="scale must be > 0"):
        ResidualOnBatchedController(_vec(1), FeedbackController.for_env, scale=0.0)
    with pytest.raises(ValueError, match="rows"):
        ResidualOnBatchedController(_vec(2), lambda v: ZeroCorrection(num_envs=3))
    wrapped.close()


@pytest.mark.parametrize("base", ["cascade", "calibrating_cascade"])
def test_residual_on_cascade_trains_natively_and_evaluates_on_pybullet(tmp_path, base):
    """``residual_on: cascade`` (or the calibrating cascade) trains on the batched backend
    (the batched controller inside the VecEnv); ``agents.evaluate`` adds the one-env
    controller back on the PyBullet env."""
    pytest.importorskip("stable_baselines3")
    import yaml

    from agents import evaluate as ev
    from agents import train as tr
    from ucpr_gym.evaluation.loop import evaluate
    from ucpr_gym.training.sb3.environments import make_env_fn
    from ucpr_gym.training.sb3.vec_envs import make_native_vec_env

    env_kwargs = {"speed": 16.0, "control_hz": 10}
    config = tmp_path / "ppo.yaml"
    hyper = {
        "n_timesteps": 128,
        "policy": "MlpPolicy",
        "n_envs": 2,
        "residual_on": base,
        "n_steps": 64,
        "batch_size": 64,
        "n_epochs": 1,
        "policy_kwargs": {"net_arch": [16, 16], "log_std_init": -3.0},
    }
    config.write_text(yaml.safe_dump({"UCPR-v0": hyper}))
    run = tr.train(
        "UCPR-v0",
        "ppo",
        config,
        log_folder=tmp_path / "runs",
        env_kwargs=env_kwargs,
        eval_freq=0,
        progress_bar=False,
    )
    cfg = yaml.safe_load((run / "config.yml").read_text())
    assert cfg["residual_on"] == base and cfg["vec_env"] == "native"
    venv = make_native_vec_env("UCPR-v0", 2, 0, env_kwargs, residual_on=base)
    assert isinstance(venv.venv.venv, ResidualOnBatchedController)
    venv.close()
    env = make_env_fn("UCPR-v0", env_kwargs)
    policy, _ = ev.load_model_policy(run, env)
    assert policy.name.startswith(f"ppo+{base}:") and policy.base.name == base
    env.close()
    mk = lambda: make_env_fn("UCPR-v0", env_kwargs)  # noqa: E731
    learned = evaluate(mk, policy, [10000])
    probe = mk()
    controller = CONTROLLERS[base]
    cascade = evaluate(mk, controller(probe), [10000])
    probe.close()
    # a small-std residual stays near the controller it was trained on
    assert learned.episodes[0].rms_error_m < 3 * cascade.episodes[0].rms_error_m


def test_residual_partial_reset_restarts_only_those_rows():
    wrapped = ResidualOnBatchedController(_vec(2), CascadeController.for_env)
    wrapped.reset(seed=[4, 6])
    for _ in range(5):
        wrapped.step(np.zeros((2, 3), np.float32))
    ctrl = wrapped.controller
    kept = ctrl._integral[1].copy()
    obs, infos = wrapped.reset(options={"reset_mask": np.array([True, False])})
    assert ctrl._fresh.tolist() == [True, False]
    np.testing.assert_array_equal(ctrl._integral[1], kept)
    np.testing.assert_array_equal(wrapped._info["correction_m"][0], 0.0)  # the new episode's
    assert np.abs(wrapped._info["correction_m"][1]).max() > 0  # the running one's
    wrapped.close()
