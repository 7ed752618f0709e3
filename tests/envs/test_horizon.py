"""The episode horizon follows the kwargs: plain ``gymnasium.make``, Gymnasium's ``make_vec``,
SB3's ``make_vec_env`` and sb3-contrib's TimeFeatureWrapper all see the whole loop."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest


def _episode(env, seed=0):
    """Steps until the episode ends with zero actions; returns (steps, terminated, info)."""
    env.reset(seed=seed)
    zero = np.zeros(env.action_space.shape, np.float32)
    n = 0
    while True:
        _, _, term, trunc, info = env.step(zero)
        n += 1
        if term or trunc:
            return n, term, info


@pytest.mark.parametrize(("speed", "steps"), [(4.0, 1000), (8.0, 500), (16.0, 250)])
def test_plain_make_runs_the_whole_loop_at_every_speed(speed, steps):
    env = gym.make("UCPR-v0", speed=speed)
    # 80 s loop / speed at 50 Hz
    assert env.spec.max_episode_steps == steps == round(80.0 / speed * 50)
    n, term, info = _episode(env)
    assert (n, term) == (steps, False)  # truncated by the env itself when the loop is done
    assert "is_success" in info and info["rms_tracking_error_m"] > 0
    env.close()


@pytest.mark.parametrize(
    ("kwargs", "steps"),
    [({"control_hz": 25.0}, 250), ({"n_loops": 2}, 1000), ({"speed": 16.0, "n_loops": 3}, 750)],
)
def test_control_rate_and_loops_set_the_horizon(kwargs, steps):
    env = gym.make("UCPR-v0", **kwargs)
    assert env.spec.max_episode_steps == steps == env.unwrapped.episode_steps
    env.close()


@pytest.mark.parametrize(("speed", "steps"), [(2.0, 2000), (4.0, 1000), (8.0, 500)])
def test_masts_spec_follows_speed(speed, steps):
    env = gym.make("UCPR-Masts-v0", speed=speed)
    assert env.spec.max_episode_steps == steps == env.unwrapped.episode_steps
    env.close()


def test_no_time_limit_wrapper_unless_asked():
    env = gym.make("UCPR-v0", speed=4.0)
    assert "TimeLimit" not in str(env)
    env.close()
    env = gym.make("UCPR-v0", speed=4.0, max_episode_steps=30)
    assert "TimeLimit" in str(env) and env.spec.max_episode_steps == 30
    n, term, _ = _episode(env)
    assert (n, term) == (30, False)
    env.close()


def test_spec_round_trip_recreates_the_same_horizon():
    env = gym.make("UCPR-v0", speed=4.0)
    again = gym.make(gym.envs.registration.EnvSpec.from_json(env.spec.to_json()))
    assert again.spec.max_episode_steps == 1000 == again.unwrapped.episode_steps
    assert again.spec.kwargs == {"speed": 4.0}
    env.close()
    again.close()


def test_make_vec_sub_envs_see_the_horizon():
    venv = gym.make_vec("UCPR-v0", num_envs=2, vectorization_mode="sync", speed=16.0)
    assert [e.spec.max_episode_steps for e in venv.envs] == [250, 250]
    venv.reset(seed=[0, 1])
    zero = np.zeros(venv.action_space.shape, np.float32)
    for k in range(1, 251):
        _, _, term, trunc, _ = venv.step(zero)
        assert not term.any()
        assert trunc.all() == (k == 250), k
    venv.close()


def test_sb3_monitor_and_time_feature_see_the_whole_loop():
    from sb3_contrib.common.wrappers import TimeFeatureWrapper
    from stable_baselines3.common.env_util import make_vec_env

    venv = make_vec_env("ucpr_gym:UCPR-v0", n_envs=1, seed=0, env_kwargs={"speed": 4.0})
    venv.reset()
    zero = np.zeros((1, *venv.action_space.shape), np.float32)
    for _ in range(1000):
        _, _, done, infos = venv.step(zero)
        if done[0]:
            break
    assert infos[0]["episode"]["l"] == 1000 and "is_success" in infos[0]
    venv.close()
    # the time feature is 1 - t / max_episode_steps: it reads the spec's horizon
    wrapped = TimeFeatureWrapper(gym.make("UCPR-v0", speed=4.0))
    wrapped.reset(seed=0)
    obs = wrapped.step(zero[0])[0]
    assert obs[-1] == pytest.approx(1.0 - 1.0 / 1000)
    wrapped.close()


def test_masts_v1_horizon_is_its_decisions():
    """A UCPR-Masts-v1 ``step`` is one decision: the spec (what TimeFeatureWrapper reads) counts
    the step calls of a whole episode, not the control steps inside them."""
    env = gym.make("UCPR-Masts-v1", randomization=False)
    base = env.unwrapped
    assert env.spec.max_episode_steps == base.decision_steps == 40
    assert base.episode_steps == 1000
    env.reset(seed=0, options={"obstacles": []})
    n, term = 0, False
    zero = np.zeros(env.action_space.shape, np.float32)
    while True:
        *_, term, trunc, _ = env.step(zero)
        n += 1
        if term or trunc:
            break
    assert (n, term) == (40, False)
    env.close()
    fast = gym.make("UCPR-Masts-v1", decision_hz=5.0)
    assert fast.spec.max_episode_steps == fast.unwrapped.decision_steps == 100
    fast.close()


@pytest.mark.parametrize(
    ("env_id", "kwargs", "fps"),
    [
        ("UCPR-v0", {}, 50),
        ("UCPR-v0", {"control_hz": 25}, 25),
        ("UCPR-Masts-v0", {"control_hz": 20}, 20),
        ("UCPR-Masts-v1", {}, 2.0),
        ("UCPR-Masts-v1", {"decision_hz": 5.0}, 5.0),
    ],
)
def test_render_fps_is_the_step_rate(env_id, kwargs, fps):
    """One frame per ``step``: RecordVideo plays at real speed at any control or decision rate,
    and the class's metadata is not changed by an instance."""
    env = gym.make(env_id, **kwargs)
    assert env.metadata["render_fps"] == fps == env.unwrapped.metadata["render_fps"]
    assert type(env.unwrapped).metadata["render_fps"] in (50, 2)
    env.close()
