"""``randomization_curriculum: F`` (an agent config's key): the domain randomisation widens
during training, from the nominal robot to the env's own ranges.

At a run's step t (counted from the start of this run) the training envs draw each new episode
from ``full.scaled(min(1, t / (F · n_timesteps)))``
(:meth:`~ucpr_gym.envs.randomization.Randomization.scaled`, in steps of 1 %), where ``full`` is
the env's randomisation when the run starts: from F of the run on, the training envs are the
env as configured. Episodes already running keep the draw they started with; the evaluation
env of the callback always draws from ``full``. It acts on the batched backend (``--vec-env
native``: the vector env's ``randomization``, which every reset reads); other vec envs are
refused in one line before anything is made. ``config.yml`` records F, and TensorBoard logs
the fraction in use (``curriculum/randomization_fraction``).
"""

from __future__ import annotations

import math
from typing import Any

from stable_baselines3.common.callbacks import BaseCallback

from ucpr_gym.envs.randomization import Randomization
from ucpr_gym.errors import CliError
from ucpr_gym.training.sb3.native_vec import NATIVE
from ucpr_gym.training.sb3.vec_envs import native_base

__all__ = ["LEVELS", "RandomizationCurriculum", "check_curriculum"]

#: The fraction moves in steps of 1 / LEVELS (a new ``Randomization`` at most this often).
LEVELS = 100


def check_curriculum(value: Any, vec_env: str, where: str) -> float | None:
    """The config's ``randomization_curriculum`` (``None``: off) as a float in (0, 1];
    CliError otherwise, or where the vec env is not ``native``."""
    if value is None:
        return None
    ok = isinstance(value, (int, float)) and not isinstance(value, bool)
    if not ok or not math.isfinite(value) or not 0 < value <= 1:
        raise CliError(
            f"{where}: randomization_curriculum must be a fraction of the run in (0, 1], "
            f"got {value!r}"
        )
    if vec_env != NATIVE:
        raise CliError(
            f"{where}: randomization_curriculum needs --vec-env native (the batched backend), "
            f"got {vec_env}"
        )
    return float(value)


class RandomizationCurriculum(BaseCallback):
    """Sets the training vector env's ``randomization`` as the module docstring says."""

    def __init__(self, venv: Any, fraction: float, n_timesteps: int):
        super().__init__()
        self.base = native_base(venv)
        if self.base is None or not isinstance(
            getattr(self.base, "randomization", None), Randomization
        ):
            raise CliError("randomization_curriculum: the training env has no batched backend")
        self.full: Randomization = self.base.randomization
        self.steps_to_full = max(1.0, fraction * n_timesteps)
        self.level = 0.0
        self._start = 0
        self.base.randomization = self.full.scaled(0.0)  # before learn() resets the envs

    def fraction_at(self, steps: int) -> float:
        """The fraction of the ranges in use ``steps`` env steps into the run."""
        return math.floor(LEVELS * min(1.0, steps / self.steps_to_full)) / LEVELS

    def _set(self, steps: int) -> None:
        level = self.fraction_at(steps)
        if level != self.level:
            self.level = level
            self.base.randomization = self.full.scaled(level)
        self.logger.record("curriculum/randomization_fraction", self.level)

    def _on_training_start(self) -> None:
        self._start = self.num_timesteps
        self._set(0)

    def _on_step(self) -> bool:
        self._set(self.num_timesteps - self._start)
        return True

    def _on_training_end(self) -> None:
        self.base.randomization = self.full  # the env as configured, whatever stopped the run
