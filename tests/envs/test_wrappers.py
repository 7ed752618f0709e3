"""A learned residual on a scripted controller: zero residual is exactly the controller."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import ucpr_gym  # noqa: F401
from ucpr_gym.baselines import FeedbackController, ZeroCorrection
from ucpr_gym.envs.wrappers import ResidualOnController
from ucpr_gym.evaluation.loop import run_episode


def test_zero_residual_equals_controller():
    plain = gym.make("UCPR-v0")
    direct = run_episode(plain, FeedbackController.for_env(plain), seed=4)
    wrapped = ResidualOnController(gym.make("UCPR-v0"), FeedbackController.for_env)
    via = run_episode(wrapped, ZeroCorrection(), seed=4)
    assert via == direct
    plain.close()
    wrapped.close()


def test_residual_adds_and_validates():
    env = ResidualOnController(gym.make("UCPR-v0"), lambda e: ZeroCorrection(), scale=0.5)
    env.reset(seed=0)
    _, _, _, _, info = env.step(np.ones(3, np.float32))
    np.testing.assert_array_equal(info["controller_action"], 0)
    assert info["correction_m"] == pytest.approx(np.full(3, 0.5 * 0.01 * 0.02))
    with pytest.raises(ValueError, match="finite with shape"):
        env.step(np.array([np.nan, 0, 0], np.float32))
    with pytest.raises(ValueError, match="scale must be > 0"):
        ResidualOnController(gym.make("UCPR-v0"), lambda e: ZeroCorrection(), scale=0)
    env.close()
