"""UCPR-v0 scripted-baseline table: every baseline × every planner on the same seeds.

    python benchmarks/baseline_table.py [--seeds 10] [--first-seed 10000] [--speed 8]

Prints a Markdown table (mean ± std over episodes) of RMS/max tracking error, slack, tension
ripple, min tension and return; the README's baseline table comes from this script.
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym

import ucpr_gym  # noqa: F401
from ucpr_gym.baselines import scripted_baselines
from ucpr_gym.evaluation import EvaluationResult, evaluate, results_markdown
from ucpr_gym.planning.reference import METHODS


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--first-seed", type=int, default=10_000)
    parser.add_argument("--speed", type=float, default=8.0)
    args = parser.parse_args()
    seeds = range(args.first_seed, args.first_seed + args.seeds)
    results = []
    t0 = time.perf_counter()
    for planner in METHODS:

        def make(planner=planner):
            return gym.make("UCPR-v0", planner=planner, speed=args.speed, max_episode_steps=-1)

        probe = make()
        for policy in scripted_baselines(probe):
            res = evaluate(make, policy, seeds)
            results.append(EvaluationResult(f"{policy.name} / {planner}", res.episodes))
        probe.close()
    print(
        f"UCPR-v0, speed {args.speed:g}, seeds {seeds.start}-{seeds.stop - 1} "
        f"({time.perf_counter() - t0:.0f} s)"
    )
    print(
        results_markdown(
            results,
            [
                "rms_error_m",
                "max_error_m",
                "slack_events",
                "tension_ripple_n_s",
                "min_tension_n",
                "episode_return",
                "success",
            ],
        )
    )


if __name__ == "__main__":
    main()
