"""Shared fixtures."""

from __future__ import annotations

import numpy as np
import pytest

from ucpr_gym.params import RobotParams, default_robot


@pytest.fixture
def robot() -> RobotParams:
    return default_robot()


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(12345)
