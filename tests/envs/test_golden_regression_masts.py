"""Golden regression of ``UCPR-Masts-v0``: seed 2024 and a fixed mast-moving action sequence.

The simulator is deterministic, so the stored final observation, reward sums and info values
(``tests/data/golden_masts_v0.npz``) are compared to 1e-9. Update them on purpose only, when a
behaviour change is intended: ``python tests/envs/test_golden_regression_masts.py --write``.
"""

from __future__ import annotations

import sys
from pathlib import Path

import gymnasium as gym
import numpy as np

import ucpr_gym  # noqa: F401  (registers the ids)

DATA = Path(__file__).parents[1] / "data" / "golden_masts_v0.npz"
SEED, N_STEPS = 2024, 150
RTOL, ATOL = 1e-9, 1e-12
_TERMS = ("clearance", "collision", "tracking", "tension_margin", "mast_effort", "failure")


def actions() -> np.ndarray:
    """(150, 6) float32: every mast angle and height swept with its own frequency and phase."""
    t = np.arange(N_STEPS)[:, None]
    freq = np.array([0.05, 0.07, 0.09, 0.06, 0.08, 0.10])
    return (0.8 * np.sin(t * freq + np.arange(6))).astype(np.float32)


def rollout() -> dict[str, np.ndarray]:
    """The quantities the golden file stores, from the current code."""
    env = gym.make("UCPR-Masts-v0")
    obs, _ = env.reset(seed=SEED)
    total, term_sums, motion = 0.0, dict.fromkeys(_TERMS, 0.0), np.zeros(6)
    for a in actions():
        obs, r, term, trunc, info = env.step(a)
        assert not term and not trunc
        total += r
        for k in _TERMS:
            term_sums[k] += info["reward_terms"][k]
        motion += np.abs(info["mast_motion"])
    env.close()
    return {
        "obs": obs.astype(np.float64),
        "reward_sum": np.array(total),
        "term_sums": np.array([term_sums[k] for k in _TERMS]),
        "mast_travel": motion,
        "p_m": info["p_m"],
        "tensions_n": info["tensions_n"],
        "mast_measured": info["mast_measured"],
        "cable_clearance_m": info["cable_clearance_m"],
        "tracking_error_m": np.array(info["tracking_error_m"]),
    }


def test_golden_regression_masts():
    """Seed 2024 + fixed mast motion -> the stored observation, rewards and info values."""
    got, want = rollout(), np.load(DATA)
    assert sorted(got) == sorted(want.files)
    # the actions really move the masts (>= 0.05 rad / 1 cm of accumulated travel per mast)
    assert np.all(want["mast_travel"][:3] > 0.05) and np.all(want["mast_travel"][3:] > 0.01)
    for key in want.files:
        np.testing.assert_allclose(got[key], want[key], rtol=RTOL, atol=ATOL, err_msg=key)


if __name__ == "__main__":
    if sys.argv[1:] != ["--write"]:
        sys.exit("usage: python tests/envs/test_golden_regression_masts.py --write")
    np.savez_compressed(DATA, **rollout())
