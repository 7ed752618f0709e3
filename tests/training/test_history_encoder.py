"""``features_extractor_class: history_conv1d``: a 1-D convolution over the frame-stacked
observation history, trained, saved, loaded with nothing unpickled and evaluated."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from gymnasium import spaces

import ucpr_gym  # noqa: F401  (registers the ids)
from agents import evaluate as ev
from agents import train as tr
from agents.common import make_env_fn
from tests.tiny_ppo import FAST_ENV, TINY_PPO, ppo_config, train_tiny
from ucpr_gym.config_io import ConfigError
from ucpr_gym.errors import CliError
from ucpr_gym.training.options.history_encoder import HistoryConv1dExtractor
from ucpr_gym.training.sb3.factory import algo_class, load_hyperparams
from ucpr_gym.training.sb3.frame_stack import ObservationHistory
from ucpr_gym.training.sb3.model_zip import export_actor

CONV = {
    "frame_stack": 16,
    "policy_kwargs": {
        **TINY_PPO["policy_kwargs"],
        "features_extractor_class": "history_conv1d",
        "features_extractor_kwargs": {"channels": 4},
    },
}


def _config(tmp_path, **extra):
    return ppo_config(tmp_path, **{**CONV, **extra})


def test_the_encoder_reads_the_whole_history_and_passes_the_newest_frame():
    d, n = 5, 16
    space = spaces.Box(-np.inf, np.inf, (n * d,), np.float32)
    enc = HistoryConv1dExtractor(space, n_frames=n, channels=3, kernel_size=4, stride=2)
    # two layers along 16 steps: 7, then 2 outputs of 3 filters, then the newest 5 entries
    assert enc.features_dim == 3 * 2 + d
    x = torch.randn(2, n * d)
    with torch.no_grad():
        y = enc(x)
        np.testing.assert_array_equal(y[:, -d:], x[:, -d:])  # the newest frame, unchanged
        older = x.clone()
        older[:, :d] += 1.0  # the oldest frame only
        assert not torch.allclose(enc(older)[:, :-d], y[:, :-d])
    for bad, message in (
        ({"n_frames": 1}, "needs frame_stack >= 2"),
        ({"n_frames": 16, "kernel_size": 9}, "leave nothing of a history of 16 frames"),
        ({"n_frames": 16, "channels": 0}, r"channels must be an integer in 1…4096, got 0"),
        ({"n_frames": 16, "stride": True}, "stride must be an integer"),
        ({"n_frames": 3}, r"frames split the observation \(80 entries, n_frames 3\)"),
    ):
        with pytest.raises(ValueError, match=message):
            HistoryConv1dExtractor(space, **bad)


def test_a_run_trains_saves_and_evaluates_on_the_stacked_history(tmp_path):
    run = train_tiny(tmp_path, _config(tmp_path, residual_on="cascade"))
    env = make_env_fn("UCPR-v0", FAST_ENV)
    policy, _ = ev.load_model_policy(run, env)  # the zip, with nothing unpickled
    assert isinstance(policy.model.policy.features_extractor, HistoryConv1dExtractor)
    assert policy.actor is None  # not an MLP actor file: the model itself acts
    obs, info = env.reset(seed=3)
    policy.reset()
    replay = ObservationHistory(env.observation_space, 16)
    replay.reset()
    base = policy.base.__class__.for_env(env)
    base.reset()
    for _ in range(3):
        action = policy.act(obs, info)
        expected, _ = policy.model.predict(policy.normalize(replay(obs)), deterministic=True)
        np.testing.assert_allclose(action, np.clip(base.act(obs, info) + expected, -1, 1))
        obs, _, _, _, info = env.step(action)
    env.close()
    with pytest.raises(CliError, match="not an MLP actor the actor file expresses"):
        export_actor(run, algo_class("ppo"))
    assert not (run / "actor.json").exists()


def test_without_a_history_or_off_sb3_it_is_refused_before_any_folder(tmp_path):
    with pytest.raises(CliError, match="history_conv1d needs frame_stack >= 2, got 1"):
        tr.train(
            "UCPR-v0",
            "ppo",
            _config(tmp_path, frame_stack=1),
            log_folder=tmp_path / "runs",
            progress_bar=False,
        )
    assert not (tmp_path / "runs").exists()
    kwargs = CONV["policy_kwargs"]
    for bad, message in (
        ({**kwargs, "features_extractor_class": "cnn"}, r"'cnn' not in \['history_conv1d'\]"),
        ({**kwargs, "features_extractor_kwargs": {"n_frames": 4}}, "without n_frames"),
        ({**kwargs, "features_extractor_kwargs": [4]}, "must be a mapping"),
    ):
        with pytest.raises(ConfigError, match=message):
            load_hyperparams(_config(tmp_path, policy_kwargs=bad), "ppo", "UCPR-v0")
