"""Gymnasium's RecordVideo on a UCPR env (needs the ``video`` extra: moviepy)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest


def test_record_video_writes_a_short_mp4(tmp_path):
    pytest.importorskip("moviepy", reason="the video extra is not installed")
    imageio = pytest.importorskip("imageio.v2")
    env = gym.make("UCPR-v0", render_mode="rgb_array", width=96, height=64, speed=16.0)
    env = gym.wrappers.RecordVideo(
        env, str(tmp_path / "videos"), episode_trigger=lambda k: k == 0, disable_logger=True
    )
    env.reset(seed=0)
    zero = np.zeros(env.action_space.shape, np.float32)
    for _ in range(5):
        env.step(zero)
    env.close()  # writes the clip of the unfinished episode
    (video,) = (tmp_path / "videos").glob("*.mp4")
    frames = imageio.mimread(video)
    assert len(frames) == 6  # the reset frame and one per step
    assert frames[0].shape[:2] == (64, 96)
    assert np.ptp(np.asarray(frames[0], float)) > 0  # a rendered scene, not a blank frame
