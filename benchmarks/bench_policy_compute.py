"""Compute per decision of a learned policy on UCPR-Masts-v1: numpy actor vs SB3's ``predict``.

Usage: ``.venv/bin/python benchmarks/bench_policy_compute.py [MODEL] [N_LAYOUTS]`` (default
``pretrained:UCPR-Masts-v1``, 10 test layouts). Runs the model on the first N 1-obstacle test
layouts (episode j with seed 10000 + j) three ways in one process, interleaved per layout —
as ``agents.evaluate`` does (its numpy forward pass, ``training/sb3/numpy_actor.py``), through
SB3's ``model.predict``, and with the scripted ``mast_route`` planner — and prints the median
over episodes of each one's compute per decision (``EpisodeMetrics.compute_per_decision_s``:
median ``act`` time plus the ``reset`` setup spread over the decisions, wall clock). The
numpy and ``predict`` runs must take the same actions to float32 rounding: the script checks
that both episodes end alike. A model with an action grid (``config.yml`` ``action_grid``) is
snapped to it in both (:mod:`ucpr_gym.training.sb3.action_grid`), so its figures include the snap.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np

import ucpr_gym  # noqa: F401 - registers the ids
from ucpr_gym.baselines import scripted_baselines
from ucpr_gym.evaluation.loop import run_episode
from ucpr_gym.training.sb3.model_policy import load_model_policy


class _Predict:
    """The same policy with the numpy actor switched off: every action from SB3's predict."""

    def __init__(self, policy):
        self.inner, self.name = policy, f"{policy.name} (SB3 predict)"

    def reset(self) -> None:
        self.inner.reset()

    def act(self, obs, info):
        z = self.inner.normalize(obs)
        action = np.asarray(self.inner.model.predict(z, deterministic=True)[0], dtype=np.float32)
        grid = self.inner.action_grid
        return action if grid is None else grid.snap(action)


def main() -> None:
    model = sys.argv[1] if len(sys.argv) > 1 else "pretrained:UCPR-Masts-v1"
    n = int(sys.argv[2]) if len(sys.argv) > 2 else 10
    env = gym.make("UCPR-Masts-v1", split="test")
    policy, _ = load_model_policy(Path(model), env)
    if policy.actor is None:
        sys.exit(f"{model}: not an MLP actor-critic, it always runs through SB3's predict")
    planner = next(b for b in scripted_baselines(env) if b.name == "mast_route")
    pool = env.unwrapped.bank.indices((1,), "test")
    runs = {"numpy actor": [], "SB3 predict": [], "mast_route": []}
    for j in range(min(n, len(pool))):
        opts = {"bank_index": int(pool[j])}
        a = run_episode(env, policy, 10_000 + j, options=opts)
        b = run_episode(env, _Predict(policy), 10_000 + j, options=opts)
        c = run_episode(env, planner, 10_000 + j, options=opts)
        if (a.steps, a.terminated) != (b.steps, b.terminated):
            print(f"layout {j}: numpy and predict episodes differ ({a.steps} vs {b.steps} steps)")
        for key, m in zip(runs, (a, b, c), strict=True):
            runs[key].append(m.compute_per_decision_s * 1e3)
    load = " ".join(f"{x:.2f}" for x in os.getloadavg())
    print(f"{model}, {len(runs['mast_route'])} test layouts, load average {load}")
    for key, ms in runs.items():
        print(f"  {key:12s} compute per decision: median {np.median(ms):.3f} ms")
    ratio = np.median(runs["mast_route"]) / np.median(runs["numpy actor"])
    ratio_sb3 = np.median(runs["mast_route"]) / np.median(runs["SB3 predict"])
    print(f"  planner / numpy actor {ratio:.1f}x, planner / SB3 predict {ratio_sb3:.1f}x")
    env.close()


if __name__ == "__main__":
    main()
