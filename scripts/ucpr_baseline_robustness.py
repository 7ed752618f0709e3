"""How often does each UCPR-v0 feedback baseline fail? Thousands of episodes on the batched backend.

    python scripts/ucpr_baseline_robustness.py [--seeds 0-3839] [--num-envs 64]
        [--baselines integral,cascade,calibrating_cascade]

Runs each scripted feedback controller on ``UCPR-v0`` (default kwargs) on the batched numpy
backend, whose episodes are PyBullet's step for step, ``--num-envs`` robots at a time, one
episode per seed, and prints per controller: the episodes that ended early (slack, overload
or tracking error, with their seeds), the episodes with any slack step, and the mean RMS
tracking error of the episodes that ran to the end. A 20-seed evaluation cannot see a
failure rate of 1 in 1,000; this can. Seeds below the held-out 10000 only.
"""

from __future__ import annotations

import argparse

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode

import ucpr_gym  # noqa: F401  (registers the ids)
from ucpr_gym.seeds import seed_range_below_held_out
from ucpr_gym.training.sb3.environments import make_controller
from ucpr_gym.training.sb3.factory import RESIDUAL_BASES

DEFAULT_BASELINES = ("integral", "cascade", "calibrating_cascade")


def step_metric(info: dict, key: str) -> np.ndarray:
    """``info[key]`` (N,) of the step just taken: for the rows whose episode ended in it, the
    vector env has already reset them and their step's values are in ``final_info``."""
    ended = np.asarray(info.get("_final_info", False), dtype=bool)
    if not ended.any():
        return np.asarray(info[key], dtype=float)
    final = np.asarray(info["final_info"][key], dtype=float)
    return np.where(ended, final, np.asarray(info.get(key, final), dtype=float))


def run_batched(name: str, seeds: list[int], num_envs: int) -> dict[str, object]:
    """Controller ``name`` on consecutive ``seeds``, ``num_envs`` episodes at a time: the
    seeds that ended early, those with a slack step, and the RMS errors (m) of the rest."""
    early, slack, rms = [], [], []
    for start in range(0, len(seeds), num_envs):
        chunk = seeds[start : start + num_envs]
        vec = gym.make_vec("UCPR-v0", num_envs=len(chunk), autoreset_mode=AutoresetMode.SAME_STEP)
        obs, info = vec.reset(seed=chunk[0])  # sub-env i gets seed chunk[0] + i
        ctrl = make_controller(name, vec)
        ctrl.reset()
        steps = int(vec.unwrapped.episode_steps)
        alive = np.ones(len(chunk), dtype=bool)
        slacked = np.zeros(len(chunk), dtype=bool)
        sq = np.zeros(len(chunk))
        for k in range(steps):
            obs, _, terminated, truncated, info = vec.step(ctrl.act_batch(obs, info))
            live = alive.copy()  # the rows still in their first episode before this step
            sq += np.where(live, step_metric(info, "tracking_error_m") ** 2, 0.0)
            slacked |= live & (step_metric(info, "n_slack") > 0)
            if k < steps - 1:
                alive &= ~(terminated | truncated)
        vec.close()
        early += [chunk[i] for i in np.flatnonzero(~alive)]
        slack += [chunk[i] for i in np.flatnonzero(slacked)]
        rms += list(np.sqrt(sq[alive] / steps))
    return {"early": early, "slack": slack, "rms_m": np.asarray(rms)}


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", default="0-3839", help="episode seeds, e.g. 0-3839")
    parser.add_argument("--num-envs", type=int, default=64, help="robots per batch")
    parser.add_argument(
        "--baselines",
        default=",".join(DEFAULT_BASELINES),
        help=f"comma-separated, of {', '.join(RESIDUAL_BASES)}",
    )
    args = parser.parse_args(argv)
    seeds = seed_range_below_held_out(args.seeds, "--seeds")
    names = [n.strip() for n in args.baselines.split(",") if n.strip()]
    unknown = sorted(set(names) - set(RESIDUAL_BASES) - {"pid"})
    if unknown or not names:
        known = ", ".join(RESIDUAL_BASES)
        raise SystemExit(f"--baselines must name some of {known}, got {unknown or 'none'}")
    if args.num_envs < 1:
        raise SystemExit(f"--num-envs must be >= 1, got {args.num_envs}")
    span = f"{seeds[0]}-{seeds[-1]} ({len(seeds)} episodes)"
    print(f"UCPR-v0 defaults, batched backend, seeds {span}")
    print("| controller | ended early | seeds | with a slack step | RMS err of the rest [mm] |")
    print("|---|---|---|---|---|")
    for name in names:
        r = run_batched(name, seeds, args.num_envs)
        shown = ", ".join(map(str, r["early"][:10])) + (" …" if len(r["early"]) > 10 else "")
        print(
            f"| {name} | {len(r['early'])} | {shown or '–'} | {len(r['slack'])} | "
            f"{1e3 * r['rms_m'].mean():.4f} |",
            flush=True,
        )


if __name__ == "__main__":
    main()
