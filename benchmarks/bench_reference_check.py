"""Cost of UCPR-v0's reference check (the ``ucpr plan`` tension and winch check) per reset.

    python benchmarks/bench_reference_check.py [--resets 20]

A fixed path is checked once per planner at ``make``; a random path (``path="random"``) at
every reset. Prints, for each setting, the checks run in ``--resets`` resets, the median time
of one check and the median reset time with the check and with it disabled (side by side in
one run, same seeds).
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import numpy as np

import ucpr_gym  # noqa: F401
import ucpr_gym.envs.tracking.env as tracking


def _resets(kwargs: dict, n: int, check) -> tuple[list[float], list[float]]:
    checks: list[float] = []

    def timed(*args, **kw):
        t0 = time.perf_counter()
        try:
            return check(*args, **kw)
        finally:
            checks.append(time.perf_counter() - t0)

    tracking.check_reference = timed
    env = gym.make("UCPR-v0", **kwargs).unwrapped
    checks.clear()
    resets = []
    for seed in range(n):
        t0 = time.perf_counter()
        env.reset(seed=seed)
        resets.append(time.perf_counter() - t0)
    env.close()
    return checks, resets


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--resets", type=int, default=20)
    args = parser.parse_args()
    real = tracking.check_reference
    print("| setting | checks / resets | check [ms] | reset [ms] | reset without [ms] |")
    print("|---|---|---|---|---|")
    for kwargs in (
        {},
        {"planner": "random"},
        {"path": "random"},
        {"path": "random", "planner": "random"},
    ):
        checks, with_check = _resets(kwargs, args.resets, real)
        _, without = _resets(kwargs, args.resets, lambda *a, **k: None)
        ms = f"{1e3 * np.median(checks):.1f}" if checks else "-"
        print(
            f"| {kwargs or 'defaults'} | {len(checks)} / {args.resets} | {ms} | "
            f"{1e3 * np.median(with_check):.1f} | {1e3 * np.median(without):.1f} |"
        )
    tracking.check_reference = real


if __name__ == "__main__":
    main()
