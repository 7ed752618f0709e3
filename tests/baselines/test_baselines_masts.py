"""Scripted baselines of UCPR-Masts-v0 through the shared evaluation loop."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from ucpr_gym.baselines import FixedMasts, MastPlannerPolicy, scripted_baselines
from ucpr_gym.evaluation.loop import evaluate

ID = "UCPR-Masts-v0"


def test_scripted_baselines_dispatch():
    env = gym.make(ID)
    names = [b.name for b in scripted_baselines(env)]
    assert names == ["fixed_masts", "mast_planner"]
    env.close()


def test_fixed_masts_collide_and_planner_avoids():
    mk = lambda: gym.make(ID)  # noqa: E731
    seeds = [0, 1]
    fixed = evaluate(mk, FixedMasts(), seeds)
    assert np.all(fixed.values("collisions") > 0) and fixed.mean("success") == 0.0
    env = mk()
    policy = MastPlannerPolicy(env)
    planned = evaluate(lambda: env, policy, seeds)
    assert np.all(planned.values("collisions") == 0)
    assert np.all(planned.values("min_clearance_m") > 0.01)
    assert planned.mean("rms_error_m") < 0.005
    # One timed decision per replanning block of each episode (the speed itself is a
    # benchmark, benchmarks/bench_masts.py, not a timed test).
    blocks = sum(-(-e.steps // policy.replan_steps) for e in planned.episodes)
    assert len(policy.decision_times_s) == blocks > 2
    assert all(np.isfinite(t) and t > 0 for t in policy.decision_times_s)


@pytest.mark.slow
def test_planner_collision_free_on_95_of_100_seeds():
    env = gym.make(ID)
    res = evaluate(lambda: env, MastPlannerPolicy(env), range(100))
    assert np.mean(res.values("collisions") == 0) >= 0.95
