"""Distil a scripted baseline into an SB3 PPO policy: behaviour cloning, then DAgger
(:func:`imitate`, from :mod:`~ucpr_gym.training.imitation.distil`), with the rollouts and
regression pieces it is made of. The command is ``ucpr imitate`` (:mod:`ucpr_gym.cli.imitate`,
whose docstring describes the method and the run folder)."""

from __future__ import annotations

from ucpr_gym.training.imitation.distil import (  # noqa: F401
    ACTION_GRIDS,
    HELD_OUT_SEED,
    OBS_STD_FLOOR,
    VALIDATION_SHARE,
    imitate,
)
from ucpr_gym.training.imitation.rollouts import Rollouts, collect, load_rollouts, save_rollouts
from ucpr_gym.training.sb3.regression import (
    discounted,
    fit_actor,
    fit_critic,
    reward_statistics,
)

__all__ = [
    "OBS_STD_FLOOR",
    "Rollouts",
    "collect",
    "discounted",
    "fit_actor",
    "fit_critic",
    "imitate",
    "load_rollouts",
    "reward_statistics",
    "save_rollouts",
]
