"""How much of a constant residual reaches the tracking error through a feedback base: the
residual learner's signal on UCPR-v0.

    python scripts/ucpr_residual_offset.py [--seeds 5000-5019] [--base calibrating_cascade]
        [--offsets 0.05,0.2,1] [--steps N]

A residual policy adds its action to a scripted controller's (``residual_on``). This script
adds a *constant* residual (``a`` on the first action axis, a fraction of the correction's
rate limit; 0 on the others) to the base on the batched backend, with the same seeds as a run
without it, and prints how far it moves the tracking error: the mean |Δe| over the first 10
control steps and over the steps after the first 2 s, and the RMS error of each run (over the
steps of all its episodes; an episode the residual ends early counts until it ends). A base
that re-targets its correction every step (the cascades' integrators) undoes most of a slow
residual, so what a residual changes persistently is much smaller than what it changes at
first. Validation seeds only (never the held-out 10000+); seconds on one core.
"""

from __future__ import annotations

import argparse

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode

import ucpr_gym  # noqa: F401  (registers the ids)
from ucpr_gym.envs.vector_residual import ResidualOnBatchedController
from ucpr_gym.seeds import seed_range_below_held_out
from ucpr_gym.training.sb3.environments import make_controller
from ucpr_gym.training.sb3.factory import RESIDUAL_BASES

AFTER_S = 2.0  # the steady part of an episode starts here
FIRST_STEPS = 10


def tracking_errors(base: str, seeds: list[int], residual: np.ndarray, steps: int) -> np.ndarray:
    """(steps, len(seeds)) tracking error [m] of ``base`` plus the constant ``residual``; NaN
    after an episode has ended (a residual that loses the track ends it early)."""
    venv = gym.make_vec(
        "UCPR-v0",
        num_envs=len(seeds),
        vectorization_mode="vector_entry_point",
        autoreset_mode=AutoresetMode.SAME_STEP,
    )
    venv = ResidualOnBatchedController(venv, lambda v: make_controller(base, v))
    venv.reset(seed=seeds)
    action = np.tile(np.asarray(residual, dtype=np.float32), (len(seeds), 1))
    errors, alive = [], np.ones(len(seeds), dtype=bool)
    for _ in range(steps):
        _, _, terminated, truncated, infos = venv.step(action)
        ended = np.asarray(terminated) | np.asarray(truncated)
        error = np.asarray(infos.get("tracking_error_m", np.zeros(len(seeds))), dtype=float)
        if ended.any():  # an ended episode's own last step is in final_info
            error = error.copy()
            error[ended] = np.asarray(infos["final_info"]["tracking_error_m"], dtype=float)[ended]
        errors.append(np.where(alive, error, np.nan))  # nothing of a next episode
        alive &= ~ended
    venv.close()
    return np.array(errors)


def _offsets(text: str) -> list[float]:
    try:
        values = [float(v) for v in str(text).split(",")]
    except ValueError:
        raise SystemExit(f"--offsets must be numbers in (0, 1], got {text!r}") from None
    if not values or not all(0 < v <= 1 for v in values):
        raise SystemExit(f"--offsets must be numbers in (0, 1], got {text!r}")
    return values


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", default="5000-5019", help="validation seeds, e.g. 5000-5019")
    parser.add_argument("--base", default="calibrating_cascade", help=f"one of {RESIDUAL_BASES}")
    parser.add_argument("--offsets", default="0.05,0.2,1", help="residuals, e.g. 0.05,0.2,1")
    parser.add_argument(
        "--steps", type=int, default=None, help="control steps per episode (default: all)"
    )
    args = parser.parse_args(argv)
    seeds = seed_range_below_held_out(args.seeds)
    if args.base not in RESIDUAL_BASES:
        raise SystemExit(f"--base must be one of {RESIDUAL_BASES}, got {args.base!r}")
    offsets = _offsets(args.offsets)
    probe = gym.make("UCPR-v0")
    after, limit = int(round(AFTER_S / probe.unwrapped.dt)), probe.unwrapped.episode_steps
    probe.close()
    args.steps = limit if args.steps is None else args.steps
    if not after < args.steps <= limit:
        raise SystemExit(f"--steps must be in {after + 1}…{limit}, got {args.steps}")
    none = tracking_errors(args.base, seeds, np.zeros(3), args.steps)
    print(f"UCPR-v0, residual on {args.base}, seeds {seeds[0]}-{seeds[-1]}, batched backend")
    print(
        "| constant residual | RMS err [mm] | after 2 s [mm] | mean abs Δe, first 10 steps "
        "[mm] | mean abs Δe after 2 s [mm] |"
    )
    print("|---|---|---|---|---|")

    def row(name: str, e: np.ndarray) -> str:
        d = np.abs(e - none)
        return (
            f"| {name} | {1e3 * np.sqrt(np.nanmean(e**2)):.4f} | "
            f"{1e3 * np.sqrt(np.nanmean(e[after:] ** 2)):.4f} | "
            f"{1e3 * np.nanmean(d[:FIRST_STEPS]):.4f} | {1e3 * np.nanmean(d[after:]):.4f} |"
        )

    print(row("none", none))
    for a in offsets:
        print(row(f"{a:g} (first axis)", tracking_errors(args.base, seeds, [a, 0, 0], args.steps)))


if __name__ == "__main__":
    main()
