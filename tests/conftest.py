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


@pytest.fixture
def report(request: pytest.FixtureRequest, record_property):
    """``report(message)``: a figure a test measured, kept as a JUnit property
    (``--junitxml``) and written to the terminal only when capture is off (``pytest -s``)."""
    terminal = request.config.pluginmanager.get_plugin("terminalreporter")
    count = 0

    def _report(message: str) -> None:
        nonlocal count
        record_property(f"measured_{count}", message)
        count += 1
        if terminal is not None and request.config.getoption("capture") == "no":
            terminal.write_line(f"{request.node.name}: {message}")

    return _report
