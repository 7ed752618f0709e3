"""Golden test of :meth:`MastPlanner.decide` and :func:`plan_rollout` on a fixed scene.

The scene (one box beside the paper's loop, the one ``UCPR-Masts-v0`` draws for seed 2024)
and the reference (the env's 50 Hz samples) are stored with the decisions in
``tests/data/golden_mast_planner.npz``, so the test depends on the planner alone. Decisions
are compared to 1e-12. Update on purpose only: ``python tests/masts/test_golden_mast_planner.py
--write`` (takes the reference from the env).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from ucpr_gym.geometry import Box
from ucpr_gym.masts.planner import MastPlanner, plan_rollout
from ucpr_gym.params import default_robot

DATA = Path(__file__).parents[1] / "data" / "golden_mast_planner.npz"
DT_S = 0.02
OBSTACLES = (
    Box(
        center_m=(-0.170296595364152, -0.18326690792270803, 0.20933615027647556),
        half_extents_m=(0.030268563420114254, 0.03883049651846588, 0.20933615027647556),
        yaw_rad=-1.5562518733256987,
    ),
)
SAMPLES = (0, 300, 350, 400, 450, 500, 550, 700)
# mast states the decisions start from: nominal, and one off-nominal state on every axis
STATES = np.array([np.zeros(6), [0.1, -0.2, 0.3, 0.05, -0.1, 0.02]])
REPLAN_STEPS = 25


def decisions(p_m: np.ndarray, a_m_s2: np.ndarray) -> dict[str, np.ndarray]:
    """Fresh-planner decisions (states, samples, 6), one planner's sequence (samples, 6) and
    the rollout (N, 6)."""
    robot = default_robot()

    def planner() -> MastPlanner:
        return MastPlanner(robot, OBSTACLES, p_m, a_m_s2, DT_S)

    fresh = np.array([[planner().decide(k, s) for k in SAMPLES] for s in STATES])
    one = planner()
    sequence = np.array([one.decide(k, np.zeros(6)) for k in SAMPLES])  # uses the kept target
    return {"fresh": fresh, "sequence": sequence, "rollout": plan_rollout(planner(), REPLAN_STEPS)}


def test_golden_mast_planner_decide():
    want = np.load(DATA)
    got = decisions(want["p_m"], want["a_m_s2"])
    # the scene needs the masts to move, and the off-nominal start changes some decisions
    assert np.any(want["fresh"][0] != 0) and np.any(want["fresh"][0] != want["fresh"][1])
    assert np.abs(want["rollout"]).max() > 0.1
    for key, value in got.items():
        np.testing.assert_allclose(value, want[key], rtol=1e-12, atol=1e-12, err_msg=key)


def test_no_obstacles_means_nominal():
    want = np.load(DATA)
    empty = MastPlanner(default_robot(), (), want["p_m"], want["a_m_s2"], DT_S)
    assert np.all(empty.decide(400, STATES[1]) == 0.0)


if __name__ == "__main__":
    if sys.argv[1:] != ["--write"]:
        sys.exit("usage: python tests/masts/test_golden_mast_planner.py --write")
    import gymnasium as gym

    import ucpr_gym  # noqa: F401

    env = gym.make("UCPR-Masts-v0").unwrapped
    assert env.dt == DT_S
    gen = env.generator
    np.savez_compressed(DATA, p_m=gen.p_m, a_m_s2=gen.a_m_s2, **decisions(gen.p_m, gen.a_m_s2))
