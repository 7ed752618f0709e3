"""A 1-D convolution over the observation history (``features_extractor_class:
history_conv1d`` in an agent config's ``policy_kwargs``, with ``frame_stack: N``).

``VecFrameStack`` (and :class:`~ucpr_gym.training.sb3.frame_stack.ObservationHistory` at
evaluation) lays the last N observations of d entries side by side, oldest first: a vector of
N·d. :class:`HistoryConv1dExtractor` reads it as d channels over N time steps, applies two
``Conv1d`` layers (``channels`` filters of width ``kernel_size``, stride ``stride``, ReLU) along
time, and returns their flattened output followed by the newest observation itself, so that the
policy and value MLPs see both what the history shows and the present unchanged. The same
weights act at every point of the history: a filter that reads a lag or a vibration from
the encoders reads it anywhere in the window, with far fewer weights than an MLP on N·d inputs.

Its policy keeps its ``model.zip`` (no actor file: the file holds MLPs only), which ``ucpr
evaluate`` loads with nothing unpickled. Imports torch and stable-baselines3.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import torch
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
from torch import nn

from ucpr_gym.errors import CliError

__all__ = ["MAX_CHANNELS", "HistoryConv1dExtractor", "with_history_frames"]

#: Most filters per layer (the bound of an MLP layer's width).
MAX_CHANNELS = 4096


class HistoryConv1dExtractor(BaseFeaturesExtractor):
    """Two ``Conv1d`` layers along the history of ``n_frames`` observations, then the newest
    observation (module docstring)."""

    def __init__(
        self,
        observation_space: gym.spaces.Box,
        n_frames: int,
        channels: int = 32,
        kernel_size: int = 4,
        stride: int = 2,
    ):
        size = int(observation_space.shape[0])
        for name, value, most in (
            ("n_frames", n_frames, 1024),
            ("channels", channels, MAX_CHANNELS),
            ("kernel_size", kernel_size, 64),
            ("stride", stride, 64),
        ):
            if isinstance(value, bool) or not isinstance(value, int) or not 1 <= value <= most:
                raise ValueError(
                    f"history_conv1d: {name} must be an integer in 1…{most}, got {value!r}"
                )
        if n_frames < 2 or size % n_frames:
            raise ValueError(
                f"history_conv1d: needs frame_stack >= 2 whose frames split the observation "
                f"({size} entries, n_frames {n_frames})"
            )
        d = size // n_frames
        length = n_frames
        for _ in range(2):
            length = (length - kernel_size) // stride + 1
        if length < 1:
            raise ValueError(
                f"history_conv1d: kernel_size {kernel_size} and stride {stride} leave nothing "
                f"of a history of {n_frames} frames (two layers)"
            )
        super().__init__(observation_space, features_dim=channels * length + d)
        self.n_frames, self.frame_size = n_frames, d
        self.conv = nn.Sequential(
            nn.Conv1d(d, channels, kernel_size, stride),
            nn.ReLU(),
            nn.Conv1d(channels, channels, kernel_size, stride),
            nn.ReLU(),
            nn.Flatten(),
        )

    def forward(self, observations: torch.Tensor) -> torch.Tensor:
        frames = observations.reshape(-1, self.n_frames, self.frame_size)
        encoded = self.conv(frames.transpose(1, 2))
        return torch.cat([encoded, frames[:, -1, :]], dim=1)


def with_history_frames(hyper: dict[str, Any], frame_stack: int, where: str) -> None:
    """Give a config's history encoder its frame count (``frame_stack``), in place; CliError
    (one line, before anything is made) for a history encoder without a history."""
    kwargs = hyper.get("policy_kwargs") or {}
    if kwargs.get("features_extractor_class") is not HistoryConv1dExtractor:
        return
    if frame_stack < 2:
        raise CliError(f"{where}: history_conv1d needs frame_stack >= 2, got {frame_stack}")
    extra = {**kwargs.get("features_extractor_kwargs", {}), "n_frames": frame_stack}
    hyper["policy_kwargs"] = {**kwargs, "features_extractor_kwargs": extra}
