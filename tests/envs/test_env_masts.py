"""UCPR-Masts-v0 against its specification (the shared contract: test_env_contract.py)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import ucpr_gym
from ucpr_gym.envs.masts.v0 import UcprMastsEnv
from ucpr_gym.geometry import Box
from ucpr_gym.masts.scenarios import obstacle_to_config

ID = "UCPR-Masts-v0"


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
    for key in (
        "tracking_error_m",
        "path_error_m",
        "tensions_n",
        "tension_rate_n_s",
        "n_slack",
        "min_clearance_m",
        "n_collisions",
        "mast_motion",
        "tension_margin_n",
        "reward_terms",
        "mast_measured",
    ):
        assert key in info
    w = env.unwrapped.weights
    assert r == pytest.approx(sum(w[k] * v for k, v in info["reward_terms"].items()))
    env.close()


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


def test_bad_actions_and_lifecycle():
    env = gym.make(ID).unwrapped
    with pytest.raises(RuntimeError, match="call reset"):
        env.step(np.zeros(6, np.float32))
    env.reset(seed=0)
    for bad, match in (
        (np.zeros(3), r"shape \(6,\), got \(3,\)"),
        (np.zeros((1, 6)), "shape"),
        (np.float32(0.0), "shape"),
        (np.array([0, np.nan, 0, 0, 0, 0]), "finite"),
        (np.array([np.inf, 0, 0, 0, 0, 0]), "finite"),
    ):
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
    [
        ({"speed": 0}, "speed must be a finite number > 0"),
        ({"control_hz": 30}, "not a multiple"),
        ({"render_mode": "ansi"}, "render_mode must be None or one of"),
        ({"reward_weights": {"clearnce": 1.0}}, r"unknown reward weight\(s\) \['clearnce'\]"),
        ({"max_obstacles": 0}, "max_obstacles must be an int >= 1"),
        ({"randomization": {"mass": (1, 2)}}, r"unknown randomization key\(s\) \['mass'\]"),
    ],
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
    assert max(errs) < 5e-4 and slack == 0  # measured 1.3e-4 m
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
