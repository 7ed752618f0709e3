"""``UCPR-v0``'s native vector env equals Gymnasium's SyncVectorEnv of PyBullet envs."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode, SyncVectorEnv

import ucpr_gym  # noqa: F401 - registers the ids
from tests.vector_equivalence import (
    OBS_ATOL,
    REW_RTOL,
    assert_make_vec_is_native,
    rollout_differences,
)
from ucpr_gym.envs.tracking.env import UcprTrackingEnv
from ucpr_gym.envs.tracking.vector import UcprTrackingVectorEnv


def _actions(steps, n, seed, aggressive=()):
    """Random actions; the sub-envs in ``aggressive`` push hard enough to lose the track."""
    rng = np.random.default_rng(seed)
    a = rng.uniform(-0.3, 0.3, (steps, n, 3))
    for i in aggressive:
        a[:, i] = np.clip(rng.uniform(-3, 3, (steps, 3)), -1, 1)  # jerky: slack runs
    return a.astype(np.float32)


def _compare(n, seed, actions, kwargs=None, check_infos=True, mode=AutoresetMode.SAME_STEP):
    """Run the native vector env and a SyncVectorEnv (autoreset ``mode``) side by side;
    returns the largest observation and relative reward differences and the episode ends."""
    kwargs = kwargs or {}
    vec = gym.make_vec("UCPR-v0", num_envs=n, autoreset_mode=mode, **kwargs)
    ref = SyncVectorEnv(
        [lambda: gym.make("UCPR-v0", **kwargs) for _ in range(n)], autoreset_mode=mode
    )
    try:
        return rollout_differences(vec, ref, seed, actions, check_infos)
    finally:
        vec.close()
        ref.close()


def test_make_vec_gives_the_native_env_with_the_single_spaces():
    assert_make_vec_is_native("UCPR-v0", 3, UcprTrackingVectorEnv, 500)


def test_whole_episodes_equal_the_pybullet_env_including_failures():
    """Randomisation and noise on; jerky actions make sub-envs fail (a slack run), the others
    run the whole 500 steps; all are reset in the same step and go on."""
    actions = _actions(520, 3, 0, aggressive=(0, 1))
    max_obs, max_rew, ends, failures = _compare(3, 0, actions)
    assert failures >= 1 and ends >= 3  # a failure and the truncations at step 500
    assert max_obs <= OBS_ATOL and max_rew <= REW_RTOL


@pytest.mark.parametrize(
    "kwargs",
    [
        {"planner": "random", "path": "random", "action_mode": "cable"},
        {"sensor_delay_steps": 0, "lookahead_s": (0.1,), "control_hz": 25, "speed": 4.0},
        {"sensor_delay_steps": 3, "randomization": False, "max_episode_steps": 120},
        {"max_error_m": 0.003, "n_loops": 2},  # tracking-loss terminations
    ],
)
def test_other_settings_equal_the_pybullet_env(kwargs):
    actions = _actions(130, 2, 1, aggressive=(0, 1))
    max_obs, max_rew, _, failures = _compare(2, 3, actions, kwargs)
    assert failures >= 1 or "max_error_m" not in kwargs
    assert max_obs <= OBS_ATOL and max_rew <= REW_RTOL


@pytest.mark.slow
@pytest.mark.parametrize("mode", list(AutoresetMode), ids=[m.name for m in AutoresetMode])
def test_hundred_seeds_equal_the_pybullet_env(mode):
    actions = _actions(505, 10, 2, aggressive=(0, 5))
    worst_obs = worst_rew = 0.0
    for seed in range(0, 100, 10):
        max_obs, max_rew, _, _ = _compare(10, seed, actions, check_infos=False, mode=mode)
        worst_obs, worst_rew = max(worst_obs, max_obs), max(worst_rew, max_rew)
    assert worst_obs <= OBS_ATOL and worst_rew <= REW_RTOL


def test_reset_seeds_and_options():
    vec = UcprTrackingVectorEnv(3)
    single = gym.make("UCPR-v0")
    try:
        obs, _ = vec.reset(seed=[5, 9, 5])
        np.testing.assert_array_equal(obs[0], obs[2])
        np.testing.assert_array_equal(obs[1], single.reset(seed=9)[0])
        obs, info = vec.reset(seed=3, options={"planner": "cycloid"})
        assert list(info["planner"]) == ["cycloid"] * 3
        np.testing.assert_array_equal(
            obs[2], single.reset(seed=5, options={"planner": "cycloid"})[0]
        )
        mask = np.array([False, True, False])
        before = obs.copy()
        obs, info = vec.reset(seed=11, options={"reset_mask": mask})
        np.testing.assert_array_equal(obs[[0, 2]], before[[0, 2]])
        np.testing.assert_array_equal(obs[1], single.reset(seed=12)[0])
        assert list(info["_planner"]) == [False, True, False]
    finally:
        vec.close()
        single.close()


def test_bad_input_raises_and_changes_nothing():
    for bad in (0, -2, 2.0, True, "4"):
        with pytest.raises(ValueError, match="num_envs must be an int >= 1"):
            UcprTrackingVectorEnv(bad)
    vec = UcprTrackingVectorEnv(3)
    with pytest.raises(RuntimeError, match="reset"):
        vec.step(np.zeros((3, 3)))
    with pytest.raises(ValueError, match="list of 3 seeds"):
        vec.reset(seed=[1, 2])
    with pytest.raises(ValueError, match="unknown reset option"):
        vec.reset(options={"speed": 2})
    vec.reset(seed=0)
    p_before = vec.physics.p.copy()
    k_before = vec.episodes.k.copy()
    for bad, msg in (
        (np.zeros(3), r"shape \(3, 3\)"),
        (np.zeros((3, 3), dtype=complex), "real numbers"),
        (np.array([["a"] * 3] * 3), "real numbers"),
    ):
        with pytest.raises(ValueError, match=msg):
            vec.step(bad)
    a = np.zeros((3, 3))
    a[2, 1] = np.nan
    with pytest.raises(ValueError, match=r"sub-env 2 must be finite, got \[0.0, nan, 0.0\]"):
        vec.step(a)
    a[2, 1] = np.inf
    with pytest.raises(ValueError, match="sub-env 2"):
        vec.step(a)
    np.testing.assert_array_equal(vec.physics.p, p_before)
    np.testing.assert_array_equal(vec.episodes.k, k_before)
    vec.close()
    with pytest.raises(RuntimeError, match="closed"):
        vec.step(np.zeros((3, 3)))
    with pytest.raises(RuntimeError, match="closed"):
        vec.reset()


@pytest.mark.parametrize(
    "kwargs",
    [
        {"speed": -1.0},
        {"planner": "spline"},
        {"action_mode": "joint"},
        {"reward_weights": {"speedy": 1.0}},
        {"sensor_delay_steps": -1},
        {"control_hz": 7},
        {"render_mode": "ascii"},
        {"randomization": {"payload_scale": (2.0, 1.0)}},
    ],
)
def test_keyword_errors_are_the_single_envs(kwargs):
    with pytest.raises(ValueError) as single:
        UcprTrackingEnv(**kwargs)
    with pytest.raises(ValueError) as vec:
        UcprTrackingVectorEnv(2, **kwargs)
    assert str(vec.value) == str(single.value)


def test_render_draws_sub_env_zero_and_human_is_refused():
    with pytest.raises(ValueError, match="not supported"):
        UcprTrackingVectorEnv(2, render_mode="human")
    vec = UcprTrackingVectorEnv(2, render_mode="rgb_array", width=64, height=48)
    try:
        vec.reset(seed=0)
        frame = vec.render()
        assert frame.shape == (48, 64, 3) and frame.dtype == np.uint8 and frame.std() > 0
    finally:
        vec.close()
