"""Gymnasium's RecordVideo on a UCPR env (needs the ``video`` extra: moviepy)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest


def test_record_video_writes_a_short_mp4(tmp_path):
    pytest.importorskip("moviepy", reason="the video extra is not installed")
    imageio_ffmpeg = pytest.importorskip("imageio_ffmpeg")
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
    n_frames, _ = imageio_ffmpeg.count_frames_and_secs(str(video))
    assert n_frames == 6  # the reset frame and one per step
    # decode the first frame (closing the reader explicitly, so that ffmpeg's pipes close)
    frames = imageio_ffmpeg.read_frames(str(video))
    try:
        meta, first = next(frames), next(frames)
    finally:
        frames.close()
    assert tuple(meta["size"]) == (96, 64)
    pixels = np.frombuffer(first, np.uint8).reshape(64, 96, 3)
    assert np.ptp(pixels) > 0  # a rendered scene, not a blank frame
