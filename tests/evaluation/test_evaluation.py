"""The shared evaluation loop and reward terms, on a tiny scripted environment."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from ucpr_gym.envs import rewards
from ucpr_gym.evaluation.loop import METRICS, evaluate, results_markdown, run_episode


class _Scripted(gym.Env):
    """Errors 1, 2, ..., n mm; tensions rise 1 N per step; slack on step 2; success at the end."""

    observation_space = gym.spaces.Box(-1, 1, (1,), np.float32)
    action_space = gym.spaces.Box(-1, 1, (1,), np.float32)

    def __init__(self, n=4):
        self.n = n

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.k = 0
        self.offset = float(self.np_random.uniform())
        return np.zeros(1, np.float32), {}

    def step(self, action):
        self.k += 1
        info = {
            "tracking_error_m": 1e-3 * self.k,
            "path_error_m": 2e-3,
            "tensions_n": np.array([10.0 + self.k, 20.0, 30.0 + self.offset]),
            "tension_rate_n_s": np.array([3.0, 0.0, 4.0]),
            "n_slack": int(self.k == 2),
            "min_clearance_m": 0.05 - 0.01 * self.k,
            "n_collisions": 0,
            "mast_motion": np.full(6, 0.5 * float(action[0])),
        }
        done = self.k == self.n
        if done:
            info["is_success"] = True
        return np.zeros(1, np.float32), -1.0, False, done, info


class _Const:
    name = "const"

    def __init__(self, value=1.0):
        self.value = value
        self.resets = 0

    def reset(self):
        self.resets += 1

    def act(self, obs, info):
        return np.array([self.value], np.float32)


def test_episode_metrics_from_info():
    m = run_episode(_Scripted(4), _Const(), seed=0)
    assert m.steps == 4 and m.episode_return == -4.0
    assert m.rms_error_m == pytest.approx(1e-3 * np.sqrt((1 + 4 + 9 + 16) / 4))
    assert m.max_error_m == pytest.approx(4e-3)
    assert m.rms_path_error_m == pytest.approx(2e-3)
    assert m.min_tension_n == 11.0 and m.slack_events == 1
    assert m.tension_ripple_n_s == pytest.approx(np.sqrt((9 + 0 + 16) / 3))
    assert m.min_clearance_m == pytest.approx(0.01)
    assert m.mast_travel == pytest.approx(4 * 6 * 0.5)
    assert m.success and not m.terminated


def test_evaluate_same_seeds_and_table():
    pol = _Const()
    res = evaluate(lambda: _Scripted(3), pol, seeds=[1, 2, 3])
    assert pol.resets == 3 and [e.seed for e in res.episodes] == [1, 2, 3]
    again = evaluate(lambda: _Scripted(3), _Const(), seeds=[1, 2, 3])
    np.testing.assert_array_equal(res.values("max_tension_n"), again.values("max_tension_n"))
    assert res.std("max_tension_n") > 0  # the seed changes the episode
    assert set(METRICS) <= set(res.summary())
    table = results_markdown([res])
    assert table.count("\n") == 3 and "| const | 3 |" in table
    with pytest.raises(ValueError, match="unknown metric"):
        res.values("speed")
    with pytest.raises(ValueError, match="seeds must not be empty"):
        evaluate(lambda: _Scripted(3), pol, seeds=[])


def test_reward_terms():
    assert rewards.tracking(0.002, 0.001) == -2.0
    assert rewards.tension_margin(np.array([10.0, 5.0, 2.5]), 5.0) == pytest.approx(-0.25)
    assert rewards.tension_margin(np.array([10.0, 6.0, 7.0]), 5.0) == 0.0
    assert rewards.failure(True) == -1.0 and rewards.failure(False) == 0.0
    assert rewards.slack(2) == -2.0
    assert rewards.tension_smoothness(np.array([10.0, 0.0, -10.0]), 10.0) == pytest.approx(-2 / 3)
    assert rewards.action_smoothness(np.ones(3), np.zeros(3)) == -1.0
    assert rewards.clearance(0.01, 0.02) == pytest.approx(-0.5)
    assert rewards.clearance(0.05, 0.02) == 0.0 and rewards.clearance(float("inf"), 0.02) == 0.0
    assert rewards.collision(1) == -1.0
    assert rewards.mast_effort(np.array([0.1, 0.0]), np.array([0.1, 1.0])) == pytest.approx(-0.5)


class _Collides(_Scripted):
    """_Scripted with a collision on step 2 that terminates the episode."""

    def step(self, action):
        obs, r, _, trunc, info = super().step(action)
        info["n_collisions"] = int(self.k == 2)
        return obs, r, self.k == 2, False, info


class _Slow(_Const):
    """A policy whose reset takes 20 ms and whose act takes ~1 ms."""

    def reset(self):
        import time

        time.sleep(0.02)

    def act(self, obs, info):
        import time

        time.sleep(0.001)
        return super().act(obs, info)


def test_masts_metrics_collision_free_whole_loop_slack_steps_and_compute():
    done = run_episode(_Scripted(4), _Const(), seed=0)
    assert done.collision_free and done.whole_loop and done.slack_steps == 1
    hit = run_episode(_Collides(4), _Const(), seed=0)
    assert hit.steps == 2 and hit.terminated and hit.collisions == 1
    assert not hit.collision_free and not hit.whole_loop
    slow = run_episode(_Scripted(4), _Slow(), seed=0)
    assert slow.policy_setup_s >= 0.02
    # setup spread over the 4 steps + the median act (~1 ms)
    assert 0.02 / 4 + 0.001 <= slow.compute_per_decision_s < 0.02 / 4 + 0.02
    assert slow.layout == -1 and "layout" not in METRICS and "whole_loop" in METRICS
