"""Baseline table of UCPR-Masts-v0: fixed masts vs the scripted mast planner on N seeds.

Usage: ``.venv/bin/python benchmarks/bench_masts.py [N_SEEDS]`` (default 100, ~8 min).
"""

from __future__ import annotations

import sys
import time

import gymnasium as gym
import numpy as np

import ucpr_gym  # noqa: F401 - registers the ids
from ucpr_gym.baselines import FixedMasts, MastPlannerPolicy
from ucpr_gym.evaluation.loop import evaluate, results_markdown

_COLS = [
    "rms_error_m",
    "max_error_m",
    "min_tension_n",
    "slack_events",
    "min_clearance_m",
    "collisions",
    "mast_travel",
    "success",
]


def main(argv: list[str] | None = None) -> None:
    args = sys.argv[1:] if argv is None else argv
    seeds = range(int(args[0]) if args else 100)
    env = gym.make("UCPR-Masts-v0")
    policy = MastPlannerPolicy(env)
    t0 = time.perf_counter()
    planned = evaluate(lambda: env, policy, seeds)
    wall = time.perf_counter() - t0
    fixed = evaluate(lambda: gym.make("UCPR-Masts-v0"), FixedMasts(), seeds)
    print(results_markdown([fixed, planned], _COLS))
    for res in (fixed, planned):
        print(
            f"{res.policy}: collision-free {np.mean(res.values('collisions') == 0):.2f}, "
            f"success {res.mean('success'):.2f}, terminated {res.mean('terminated'):.2f}, "
            f"worst clearance {1e3 * res.values('min_clearance_m').min():.1f} mm"
        )
    ms = 1e3 * np.asarray(policy.decision_times_s)
    print(
        f"planner decision: mean {ms.mean():.2f} ms, median {np.median(ms):.2f} ms, p95 "
        f"{np.percentile(ms, 95):.2f} ms over {ms.size} decisions; wall {wall:.0f} s"
    )
    stats = env.unwrapped.generator.stats
    print(f"scenarios: {stats}, planner rejection rate {stats.planner_rejection_rate:.3f}")


if __name__ == "__main__":
    main()
