"""Containers of the batched physics: the state and step events of N robots."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ucpr_gym.model.state import RobotState

__all__ = ["BatchEvents", "BatchState"]


@dataclass(frozen=True)
class BatchState(RobotState):
    """The true state of every robot (the fields of :class:`RobotState` with the robots on a
    leading axis N; mast values are offsets). The mast efforts are None where the state was
    read without them (:meth:`BatchedUcpr.state(efforts=False)
    <ucpr_gym.batched.physics.BatchedUcpr.state>`)."""

    mast_torque_n_m: np.ndarray | None
    mast_force_n: np.ndarray | None


@dataclass(frozen=True)
class BatchEvents:
    """Per robot and cable, over the substeps of one step (as :class:`StepEvents`)."""

    slack: np.ndarray
    overload: np.ndarray
    tension_min_n: np.ndarray
    tension_max_n: np.ndarray
    finite: np.ndarray
