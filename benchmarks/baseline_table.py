"""UCPR-v0 scripted-baseline table: every baseline × every planner on the same seeds.

    python benchmarks/baseline_table.py [--seeds 20] [--first-seed 10000] [--speed 8]
        [--planners quintic,cycloid]

Prints a Markdown table (mean ± std over episodes) of RMS/max tracking error, slack, tension
ripple, min tension and return, then the headroom per planner: the best scripted baseline's
RMS error, the privileged ``oracle``'s (the feedforward with the episode's true parameters)
and each baseline's share of the headroom closed, (best − policy) / (best − oracle). Each
baseline is built on the env it runs on (the oracle reads the episode from it). The baseline
table of ``docs/environments.md`` comes from this script (``docs/results/baselines.md``: how the
baselines' gains were chosen).
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym

import ucpr_gym  # noqa: F401
from ucpr_gym.baselines import scripted_baselines
from ucpr_gym.evaluation.loop import EvaluationResult, evaluate, results_markdown
from ucpr_gym.planning.paths.reference import METHODS

ORACLE = "oracle"


def headroom_markdown(results: dict[str, dict[str, EvaluationResult]]) -> str:
    """Per planner: best scripted and oracle RMS error and every policy's share closed."""
    lines = [
        "| planner | best scripted | its RMS [mm] | oracle RMS [mm] | headroom [mm] | "
        "share closed (per policy) |",
        "|---|---|---|---|---|---|",
    ]
    for planner, rows in results.items():
        rms = {name: r.mean("rms_error_m") for name, r in rows.items()}
        scripted = {n: v for n, v in rms.items() if n != ORACLE}
        best = min(scripted, key=scripted.get)
        room = rms[best] - rms[ORACLE]
        shares = ", ".join(f"{n} {(rms[best] - v) / room:+.2f}" for n, v in rms.items())
        lines.append(
            f"| {planner} | {best} | {1e3 * rms[best]:.3f} | {1e3 * rms[ORACLE]:.3f} | "
            f"{1e3 * room:.3f} | {shares} |"
        )
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=20)
    parser.add_argument("--first-seed", type=int, default=10_000)
    parser.add_argument("--speed", type=float, default=8.0)
    parser.add_argument("--planners", default=",".join(METHODS))
    args = parser.parse_args()
    seeds = range(args.first_seed, args.first_seed + args.seeds)
    planners = args.planners.split(",")
    unknown = sorted(set(planners) - set(METHODS))
    if unknown:
        parser.error(f"--planners: unknown {unknown}; valid: {', '.join(METHODS)}")
    results, table = [], {}
    t0 = time.perf_counter()
    for planner in planners:

        def make(planner=planner):
            return gym.make("UCPR-v0", planner=planner, speed=args.speed, max_episode_steps=-1)

        probe = make()
        names = [b.name for b in scripted_baselines(probe)]
        probe.close()
        builders = [
            lambda env, n=n: next(b for b in scripted_baselines(env) if b.name == n) for n in names
        ]
        table[planner] = {}
        for build in builders:
            env = make()
            policy = build(env)
            res = evaluate(lambda env=env: env, policy, seeds)  # on the env it was built for
            table[planner][policy.name] = res
            results.append(EvaluationResult(f"{policy.name} / {planner}", res.episodes))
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
    print()
    print(headroom_markdown(table))


if __name__ == "__main__":
    main()
