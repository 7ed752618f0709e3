"""``frame_stack`` in an agent config: SB3's VecFrameStack in training (native and dummy vec
envs), the same history for one env in evaluation and pretrained agents, and bad values."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
import yaml
from stable_baselines3.common.vec_env import DummyVecEnv, VecFrameStack

import ucpr_gym  # noqa: F401  (registers the ids)
from agents import evaluate as ev
from agents import train as tr
from agents.common import load_hyperparams, make_env_fn
from tests.tiny_ppo import FAST_ENV, ppo_config
from ucpr_gym.cli.command import CliError
from ucpr_gym.training.sb3.frame_stack import (
    MAX_FRAME_STACK,
    ObservationHistory,
    check_frame_stack,
    frame_stack_of,
)


def _config(tmp_path, **extra):
    return ppo_config(tmp_path, **extra)


def test_history_equals_vec_frame_stack_across_an_episode_end():
    """One env's ObservationHistory gives VecFrameStack's stacked observation at every step,
    also after the episode ends and the next one starts (its history restarts)."""
    kwargs = {"speed": 16.0, "max_episode_steps": 12}  # a TimeLimit ends episodes early
    venv = VecFrameStack(DummyVecEnv([lambda: gym.make("UCPR-v0", **kwargs)]), 4)
    venv.seed(7)
    single = gym.make("UCPR-v0", **kwargs)
    history = ObservationHistory(single.observation_space, 4)
    assert history.observation_space == venv.observation_space
    stacked = venv.reset()
    obs, _ = single.reset(seed=7)
    history.reset()
    rng = np.random.default_rng(0)
    ends = 0
    for _ in range(30):
        np.testing.assert_array_equal(history(obs), stacked[0])
        action = rng.uniform(-0.3, 0.3, size=3).astype(np.float32)
        stacked, _, dones, _ = venv.step(action[None])
        obs, _, terminated, truncated, _ = single.step(action)
        if terminated or truncated:
            assert dones[0]
            ends += 1
            obs, _ = single.reset()  # DummyVecEnv's autoreset draws the env's next seed
            history.reset()
    assert ends == 2
    venv.close()
    single.close()


def test_history_starts_with_zeros_and_shifts_one_observation_per_step():
    space = gym.spaces.Box(-10, 10, (2,), np.float32)
    history = ObservationHistory(space, 3)
    history.reset()
    np.testing.assert_array_equal(history(np.array([1, 2], np.float32)), [0, 0, 0, 0, 1, 2])
    np.testing.assert_array_equal(history(np.array([3, 4], np.float32)), [0, 0, 1, 2, 3, 4])
    np.testing.assert_array_equal(history(np.array([5, 6], np.float32)), [1, 2, 3, 4, 5, 6])
    history.reset()
    np.testing.assert_array_equal(history(np.array([7, 8], np.float32)), [0, 0, 0, 0, 7, 8])


@pytest.mark.parametrize("vec_env", ["native", "dummy"])
def test_trained_with_history_evaluates_with_the_same_stacked_observation(tmp_path, vec_env):
    """A run trained with frame_stack 3 records it; agents.evaluate's policy stacks the
    PyBullet env's observations as training did and feeds them, normalised, to the model."""
    run = tr.train(
        "UCPR-v0",
        "ppo",
        _config(tmp_path, frame_stack=3, residual_on="cascade"),
        log_folder=tmp_path / "runs",
        vec_env=vec_env,
        env_kwargs=FAST_ENV,
        eval_freq=32,
        eval_episodes=1,
        progress_bar=False,
    )
    cfg = yaml.safe_load((run / "config.yml").read_text())
    assert cfg["frame_stack"] == 3 and frame_stack_of(cfg) == 3
    env = make_env_fn("UCPR-v0", FAST_ENV)
    policy, _ = ev.load_model_policy(run, env)
    size = env.observation_space.shape[0]
    assert policy.model.observation_space.shape == (3 * size,)
    obs, info = env.reset(seed=3)
    policy.reset()
    first = policy.act(obs, info)
    replay = ObservationHistory(env.observation_space, 3)
    replay.reset()
    expected, _ = policy.model.predict(policy.normalize(replay(obs)), deterministic=True)
    base = policy.base.__class__.for_env(env)
    base.reset()
    np.testing.assert_allclose(first, np.clip(base.act(obs, info) + expected, -1, 1))
    obs, *_, info = env.step(first)
    second = policy.act(obs, info)
    expected, _ = policy.model.predict(policy.normalize(replay(obs)), deterministic=True)
    np.testing.assert_allclose(second, np.clip(base.act(obs, info) + expected, -1, 1))
    env.close()


def test_a_run_without_frame_stack_is_one_frame_and_old_configs_still_load():
    assert frame_stack_of({}) == 1
    assert frame_stack_of({"hyperparams": {"frame_stack": 5}}) == 1  # asked, not recorded
    assert frame_stack_of({"frame_stack": 2, "hyperparams": {"frame_stack": 5}}) == 2


@pytest.mark.parametrize("bad", [0, -1, MAX_FRAME_STACK + 1, 2.0, True, "4"])
def test_bad_frame_stack_is_refused_before_anything_runs(tmp_path, bad):
    with pytest.raises(ValueError, match=r"frame_stack must be an integer in 1…64"):
        check_frame_stack(bad, "where")
    with pytest.raises(ValueError, match=r"UCPR-v0: frame_stack must be an integer"):
        load_hyperparams(_config(tmp_path, frame_stack=bad), "ppo", "UCPR-v0")
    with pytest.raises(ValueError, match="frame_stack"):
        tr.train(
            "UCPR-v0",
            "ppo",
            _config(tmp_path, frame_stack=bad),
            log_folder=tmp_path / "runs",
            progress_bar=False,
        )
    assert not (tmp_path / "runs").exists()


def test_a_model_evaluated_with_another_history_length_is_refused(tmp_path):
    run = tr.train(
        "UCPR-v0",
        "ppo",
        _config(tmp_path, frame_stack=2),
        log_folder=tmp_path / "runs",
        env_kwargs=FAST_ENV,
        eval_freq=0,
        progress_bar=False,
    )
    cfg_file = run / "config.yml"
    cfg = yaml.safe_load(cfg_file.read_text())
    cfg_file.write_text(yaml.safe_dump({**cfg, "frame_stack": 4}))
    env = make_env_fn("UCPR-v0", FAST_ENV)
    with pytest.raises(CliError, match=r"\(4 frames stacked\)"):
        ev.load_model_policy(run, env)
    cfg_file.write_text(yaml.safe_dump({**cfg, "frame_stack": 0}))
    with pytest.raises(CliError, match="frame_stack must be an integer"):
        ev.load_model_policy(run, env)
    env.close()
