"""The PyBullet simulation of the UCPR (the only package that imports pybullet).

Main entry point: :class:`UcprSim`. Modules: ``simulator`` (UcprSim), ``kernel`` (the
physics substep loop), ``cables`` (cable, winch and mast set-point state), ``actuators``
(winch and set-point banks), ``multibody`` (builds the robot body), ``joints`` (its joint
indices), ``obstacles`` (obstacle bodies), ``bullet`` (one physics server), ``render``,
``sensors``, ``state`` (result types), ``run`` (a feedforward run). The settings live in
:mod:`ucpr_gym.settings` and the feedforward controller in :mod:`ucpr_gym.control.feedforward`
(pure numpy; re-exported here).
"""

from ucpr_gym.control.feedforward import FeedforwardExecutor, FeedforwardPlan
from ucpr_gym.settings import ActuatorParams, RenderParams, SensorParams, SimParams
from ucpr_gym.sim.sensors import SensorReading
from ucpr_gym.sim.simulator import DEFAULT_POSITION_M, UcprSim
from ucpr_gym.sim.state import Clearance, SimSnapshot, SimState, StepEvents

__all__ = [
    "DEFAULT_POSITION_M",
    "ActuatorParams",
    "Clearance",
    "FeedforwardExecutor",
    "FeedforwardPlan",
    "RenderParams",
    "SensorParams",
    "SensorReading",
    "SimParams",
    "SimSnapshot",
    "SimState",
    "StepEvents",
    "UcprSim",
]
