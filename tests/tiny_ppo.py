"""The smallest PPO run the training tests make: a few steps of 2 robots on short episodes."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml

FAST_ENV = {"speed": 16.0}  # 250-step UCPR-v0 episodes
TINY_PPO: dict[str, Any] = {
    "n_timesteps": 64,
    "policy": "MlpPolicy",
    "n_envs": 2,
    "normalize": {"norm_obs": True, "norm_reward": True},
    "n_steps": 32,
    "batch_size": 32,
    "n_epochs": 1,
    "policy_kwargs": {"net_arch": [8], "log_std_init": -2.0},
}


def ppo_config(tmp_path: Path, env_id: str = "UCPR-v0", **extra: Any) -> Path:
    """``tmp_path/ppo.yaml``: :data:`TINY_PPO` with ``extra`` for ``env_id``."""
    path = Path(tmp_path) / "ppo.yaml"
    path.write_text(yaml.safe_dump({env_id: {**TINY_PPO, **extra}}))
    return path


def train_tiny(tmp_path: Path, config: Path) -> Path:
    """One short PPO run of ``config`` on :data:`FAST_ENV` UCPR-v0, evaluated once on the
    way (so that its evaluation env is exercised); returns the run folder."""
    from agents import train as tr

    return tr.train(
        "UCPR-v0",
        "ppo",
        config,
        log_folder=Path(tmp_path) / "runs",
        env_kwargs=FAST_ENV,
        eval_freq=32,
        eval_episodes=1,
        progress_bar=False,
    )
