"""UCPR-Masts-v0 against the Gymnasium / SB3 conventions (checklist.md) and its specification."""

from __future__ import annotations

import gc
import pickle
import subprocess
import sys
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import ucpr_gym
from ucpr_gym.envs.masts import UcprMastsEnv
from ucpr_gym.envs.scenarios import obstacle_to_config
from ucpr_gym.geometry import Box

ID = "UCPR-Masts-v0"


def _rollout(env, actions, seed):
    obs, _ = env.reset(seed=seed)
    out, rewards = [obs], []
    for a in actions:
        obs, r, term, trunc, _ = env.step(a)
        out.append(obs)
        rewards.append(r)
        if term or trunc:
            break
    return np.array(out), np.array(rewards)


def test_registered_and_spaces():
    assert ID in ucpr_gym.ENV_IDS
    env = gym.make(ID)
    assert env.spec.max_episode_steps == 1000 == env.unwrapped.episode_steps
    obs, info = env.reset(seed=0)
    assert obs.dtype == np.float32 and obs.shape == env.observation_space.shape == (51,)
    assert env.action_space == gym.spaces.Box(-1, 1, (6,), np.float32)
    assert len(info["obstacles"]) >= 1
    obs, r, term, trunc, info = env.step(np.zeros(6, np.float32))
    assert isinstance(r, float) and isinstance(term, bool) and isinstance(trunc, bool)
    for key in ("tracking_error_m", "path_error_m", "tensions_n", "tension_rate_n_s", "n_slack",
                "min_clearance_m", "n_collisions", "mast_motion", "tension_margin_n",
                "reward_terms", "mast_measured"):
        assert key in info
    w = env.unwrapped.weights
    assert r == pytest.approx(sum(w[k] * v for k, v in info["reward_terms"].items()))
    env.close()


def test_make_without_prior_import():
    code = ("import gymnasium as gym; e = gym.make('ucpr_gym:UCPR-Masts-v0'); e.reset(seed=0); "
            "print(e.spec.id); e.close()")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=False)
    assert res.returncode == 0 and ID in res.stdout, res.stderr


@pytest.mark.parametrize("render_mode", [None, "rgb_array"])
def test_gymnasium_check_env_no_warnings(render_mode):
    env = gym.make(ID, render_mode=render_mode, width=64, height=48).unwrapped
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env, skip_render_check=True)
        if render_mode is not None:
            env.reset(seed=0)
            frame = env.render()
            assert frame.shape == (48, 64, 3) and frame.dtype == np.uint8 and frame.std() > 0
    env.close()


def test_sb3_check_env_no_warnings():
    from stable_baselines3.common.env_checker import check_env as sb3_check

    env = UcprMastsEnv()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        sb3_check(env, warn=True)
    env.close()


def test_determinism_two_instances_and_after_an_episode():
    actions = np.random.default_rng(0).uniform(-1, 1, (120, 6)).astype(np.float32)
    a, b = gym.make(ID), gym.make(ID)
    _rollout(b, actions[:30], seed=99)
    oa, ra = _rollout(a, actions, seed=7)
    ob, rb = _rollout(b, actions, seed=7)
    np.testing.assert_array_equal(oa, ob)
    np.testing.assert_array_equal(ra, rb)
    oc, _ = _rollout(a, actions[:20], seed=8)
    assert not np.array_equal(oa[:21], oc)
    a.close()
    b.close()


def test_reset_options_replay_and_validation():
    env = UcprMastsEnv()
    _, info = env.reset(seed=3)
    layout = [obstacle_to_config(o) for o in info["obstacles"]]
    o1, _ = env.reset(seed=4, options={"obstacles": layout})
    assert env.obstacles == info["obstacles"]
    o2, _ = env.reset(seed=4, options={"obstacles": list(info["obstacles"])})
    np.testing.assert_array_equal(o1, o2)
    with pytest.raises(ValueError, match=r"unknown reset option\(s\) \['path'\]"):
        env.reset(options={"path": "paper"})
    with pytest.raises(ValueError, match="at most max_obstacles"):
        env.reset(options={"obstacles": [Box((0.3, 0, 0.1), (0.02, 0.02, 0.1))] * 2})
    with pytest.raises(ValueError, match="'type'"):
        env.reset(options={"obstacles": [{"kind": "box"}]})
    env.close()


def test_pickle_round_trip():
    env = gym.make(ID, max_episode_steps=-1)
    clone = pickle.loads(pickle.dumps(env))
    a = np.full(6, 0.3, np.float32)
    o1, _ = env.reset(seed=5)
    o2, _ = clone.reset(seed=5)
    np.testing.assert_array_equal(o1, o2)
    np.testing.assert_array_equal(env.step(a)[0], clone.step(a)[0])
    env.close()
    clone.close()


@pytest.mark.parametrize("mode", ["sync", "async"])
def test_vector_envs_match_single(mode):
    venv = gym.make_vec(ID, num_envs=2, vectorization_mode=mode)
    obs, _ = venv.reset(seed=[11, 12])
    single = gym.make(ID)
    acts = np.random.default_rng(1).uniform(-1, 1, (5, 2, 6)).astype(np.float32)
    for i, seed in enumerate((11, 12)):
        so, _ = single.reset(seed=seed)
        np.testing.assert_array_equal(obs[i], so)
    vobs = [venv.step(a)[0] for a in acts]
    so, _ = single.reset(seed=12)
    for k in range(5):
        so = single.step(acts[k, 1])[0]
    np.testing.assert_array_equal(vobs[-1][1], so)
    venv.close()
    single.close()


def test_sb3_subproc_vec_env():
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import SubprocVecEnv

    venv = make_vec_env("ucpr_gym:UCPR-Masts-v0", n_envs=2, seed=0, vec_env_cls=SubprocVecEnv)
    venv.reset()
    obs, _, _, _ = venv.step(np.zeros((2, 6), np.float32))
    assert obs.shape == (2, 51) and np.all(np.isfinite(obs))
    venv.close()


def test_bad_actions_and_lifecycle():
    env = gym.make(ID).unwrapped
    with pytest.raises(RuntimeError, match="call reset"):
        env.step(np.zeros(6, np.float32))
    env.reset(seed=0)
    for bad, match in ((np.zeros(3), r"shape \(6,\), got \(3,\)"), (np.zeros((1, 6)), "shape"),
                       (np.float32(0.0), "shape"), (np.array([0, np.nan, 0, 0, 0, 0]), "finite"),
                       (np.array([np.inf, 0, 0, 0, 0, 0]), "finite")):
        with pytest.raises(ValueError, match=match):
            env.step(bad)
    clone = gym.make(ID).unwrapped
    clone.reset(seed=0)
    env.reset(seed=0)
    np.testing.assert_array_equal(env.step(np.full(6, 5.0))[0], clone.step(np.ones(6))[0])
    env.close()
    env.close()
    clone.close()
    with pytest.raises(RuntimeError, match="closed"):
        env.step(np.zeros(6))
    with pytest.raises(RuntimeError, match="closed"):
        env.reset()


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [({"speed": 0}, "speed must be a finite number > 0"),
     ({"control_hz": 30}, "not a multiple"),
     ({"render_mode": "ansi"}, "render_mode must be None or one of"),
     ({"reward_weights": {"clearnce": 1.0}}, r"unknown reward weight\(s\) \['clearnce'\]"),
     ({"max_obstacles": 0}, "max_obstacles must be an int >= 1"),
     ({"randomization": {"mass": (1, 2)}}, r"unknown randomization key\(s\) \['mass'\]")],
)
def test_bad_constructor_arguments(kwargs, match):
    with pytest.raises(ValueError, match=match):
        UcprMastsEnv(**kwargs)


def test_masts_move_and_end_effector_keeps_tracking():
    # Full-speed mast motion: the feedforward follows the measured masts, so the tracking
    # error stays at the UCPR-v0 level and no cable slackens.
    env = UcprMastsEnv(randomization=False, terminate_on_collision=False)
    env.reset(seed=0)
    errs, slack = [], 0
    for k in range(150):
        a = np.array([0.8, -0.8, 0.5, 1.0, -1.0, 0.5], np.float32) * np.sign(np.sin(k / 20))
        _, _, term, _, info = env.step(a)
        errs.append(info["tracking_error_m"])
        slack += info["n_slack"]
        assert not term
    assert np.abs(info["mast_measured"]).max() > 0.1
    assert max(errs) < 0.005 and slack == 0
    env.close()


def test_episode_end_flags():
    env = gym.make(ID, max_episode_steps=-1)
    env.reset(seed=0)
    done, failures = False, []
    while not done:
        _, r, term, trunc, info = env.step(np.zeros(6, np.float32))
        done = term or trunc
        failures.append(info["reward_terms"]["failure"])
    assert term and info["n_collisions"] > 0 and info["is_success"] is False
    # The failure term is paid once, on the terminating step, and dominates its reward.
    assert failures[-1] == -1.0 and not any(failures[:-1])
    assert r <= -env.unwrapped.weights["failure"]
    env.close()


def _open_connections() -> int:
    import pybullet

    return sum(pybullet.isConnected(physicsClientId=k) for k in range(64))


def test_make_close_cycles_leave_nothing_open():
    before = _open_connections()
    layout = [Box((0.3, 0.0, 0.2), (0.03, 0.03, 0.2))]
    for _ in range(10):
        env = gym.make(ID)
        env.reset(seed=0, options={"obstacles": layout})
        env.step(np.zeros(6, np.float32))
        env.close()
    gc.collect()
    assert _open_connections() == before


@pytest.mark.slow
def test_leak_200_cycles_bounded_memory():
    import resource

    layout = UcprMastsEnv().generator.sample(np.random.default_rng(0)).obstacles
    for k in range(200):
        env = gym.make(ID)
        env.reset(seed=k, options={"obstacles": layout})
        env.step(np.zeros(6, np.float32))
        env.close()
        if k == 20:
            rss20 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    gc.collect()
    assert _open_connections() == 0
    assert resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - rss20 < 100_000


@pytest.mark.slow
def test_soak_20000_random_steps_finite():
    env = gym.make(ID)
    env.reset(seed=0)
    for _ in range(20_000):
        obs, _, term, trunc, _ = env.step(env.action_space.sample())
        assert np.all(np.isfinite(obs))
        if term or trunc:
            env.reset()
    env.close()
