"""Golden regression of ``UCPR-Masts-v1``: seed 2024, a fixed layout and mast-moving decisions.

The layout is given through ``options["obstacles"]`` (so a regenerated scenario bank does not
change the result); the stored final observation, reward sum and info values
(``tests/data/golden_masts_v1.npz``) are compared to 1e-9. Update them on purpose only, when a
behaviour change is intended: ``python tests/envs/test_golden_regression_masts_v1.py --write``.
"""

from __future__ import annotations

import sys
from pathlib import Path

import gymnasium as gym
import numpy as np

import ucpr_gym  # noqa: F401  (registers the ids)
from ucpr_gym.geometry import Box, Cylinder

DATA = Path(__file__).parents[1] / "data" / "golden_masts_v1.npz"
SEED, N_DECISIONS = 2024, 8
RTOL, ATOL = 1e-9, 1e-12
LAYOUT = [
    Box((0.25, 0.1, 0.15), (0.03, 0.04, 0.15), 0.4),
    Cylinder((-0.2, -0.15, 0.12), 0.035, 0.24),
]


def actions() -> np.ndarray:
    """(8, 6) float32 decisions: every mast angle and height moved with its own phase."""
    t = np.arange(N_DECISIONS)[:, None]
    return (0.8 * np.sin(0.7 * t + np.arange(6))).astype(np.float32)


def rollout() -> dict[str, np.ndarray]:
    """The quantities the golden file stores, from the current code."""
    env = gym.make("UCPR-Masts-v1", decision_hz=5)
    obs, _ = env.reset(seed=SEED, options={"obstacles": LAYOUT})
    total = 0.0
    for a in actions():
        obs, r, term, trunc, info = env.step(a)
        assert not term and not trunc
        total += r
    env.close()
    return {
        "obs": obs.astype(np.float64),
        "reward_sum": np.array(total),
        "k": np.array(info["k"]),
        "p_m": info["p_m"],
        "tensions_n": info["tensions_n"],
        "mast_measured": info["mast_measured"],
        "cable_clearance_m": info["cable_clearance_m"],
        "min_clearance_m": np.array(info["min_clearance_m"]),
        "tracking_error_m": np.array(info["tracking_error_m"]),
    }


def test_golden_regression_masts_v1():
    """Seed 2024 + fixed layout + fixed decisions -> the stored observation, reward, info."""
    got, want = rollout(), np.load(DATA)
    assert sorted(got) == sorted(want.files)
    assert int(want["k"]) == 10 * N_DECISIONS  # 50 Hz control, 5 Hz decisions
    assert np.abs(want["mast_measured"]).max() > 0.05  # the decisions really move the masts
    for key in want.files:
        np.testing.assert_allclose(got[key], want[key], rtol=RTOL, atol=ATOL, err_msg=key)


if __name__ == "__main__":
    if sys.argv[1:] != ["--write"]:
        sys.exit("usage: python tests/envs/test_golden_regression_masts_v1.py --write")
    np.savez_compressed(DATA, **rollout())
