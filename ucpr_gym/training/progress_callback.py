"""The training progress bar of ``ucpr train`` and ``ucpr tune``: SB3's own ``progress_bar``
writes through rich to stdout, which a pipe reads; :class:`StderrProgressBar` shows the same
count of env steps with tqdm on stderr, the convention of every command
(:mod:`ucpr_gym.training.progress`)."""

from __future__ import annotations

import sys
from typing import Any

from stable_baselines3.common.callbacks import BaseCallback
from tqdm import tqdm

__all__ = ["StderrProgressBar"]


class StderrProgressBar(BaseCallback):
    """A tqdm bar (on stderr) of the env steps ``learn`` has left to take, advanced by the
    number of sub-envs at every step, as SB3's ``ProgressBarCallback`` counts them."""

    def __init__(self, desc: str = "training") -> None:
        super().__init__()
        self.desc = desc
        self.bar: Any = None

    def _on_training_start(self) -> None:
        total = self.locals["total_timesteps"] - self.model.num_timesteps
        self.bar = tqdm(total=total, desc=self.desc, unit="step", file=sys.stderr)

    def _on_step(self) -> bool:
        self.bar.update(self.training_env.num_envs)
        return True

    def _on_training_end(self) -> None:
        self.bar.close()
