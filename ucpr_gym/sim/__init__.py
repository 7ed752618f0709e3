"""The PyBullet simulation of the UCPR (the only package that imports pybullet).

Main entry point: :class:`UcprSim`; the scripted feedforward controller is
:class:`FeedforwardExecutor` (pure numpy, no pybullet).
"""

from ucpr_gym.settings import ActuatorParams, RenderParams, SensorParams, SimParams
from ucpr_gym.sim.executor import FeedforwardExecutor, FeedforwardPlan
from ucpr_gym.sim.robot import (
    DEFAULT_POSITION_M,
    Clearance,
    SimSnapshot,
    SimState,
    StepEvents,
    UcprSim,
)
from ucpr_gym.sim.sensors import SensorReading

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
