"""UCPR-v0 throughput: env steps/s, the cost of one env step against the simulator substeps it
runs (same run), and against a CartPole-v1 step.

    python benchmarks/bench_env.py [--steps 2000] [--repeats 5]

Medians of ``--repeats`` runs. Goal: env step ≤ 1.3× its substeps.
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import numpy as np

import ucpr_gym  # noqa: F401  (registers UCPR-v0)


def _time_env(env: gym.Env, steps: int, seed: int) -> float:
    env.reset(seed=seed)
    action = (
        np.zeros(env.action_space.shape, env.action_space.dtype)
        if isinstance(env.action_space, gym.spaces.Box)
        else 0
    )
    t0 = time.perf_counter()
    for _ in range(steps):
        _, _, term, trunc, _ = env.step(action)
        if term or trunc:
            env.reset()
    return (time.perf_counter() - t0) / steps


def _time_substeps(env: gym.Env, steps: int, seed: int) -> float:
    """The same simulator substeps an env step runs, called directly (no env overhead)."""
    base = env.unwrapped
    base.reset(seed=seed)
    sim, cmd, n = base._sim, base._ff.command_m[0], base.n_substeps
    t0 = time.perf_counter()
    for _ in range(steps):
        sim.step(cmd, n_substeps=n, interpolate=True)
    return (time.perf_counter() - t0) / steps


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=2000)
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    env = gym.make("UCPR-v0", max_episode_steps=-1)
    raw = env.unwrapped
    cart = gym.make("CartPole-v1")
    rows = {"env": [], "sub": [], "cart": []}
    for r in range(args.repeats):
        rows["env"].append(_time_env(raw, args.steps, r))
        rows["sub"].append(_time_substeps(raw, args.steps, r))
        rows["cart"].append(_time_env(cart, args.steps, r))
    t_env, t_sub, t_cart = (float(np.median(rows[k])) for k in ("env", "sub", "cart"))
    print(
        f"UCPR-v0 (unwrapped), {raw.n_substeps} substeps of {raw.physics_dt * 1e3:g} ms per "
        f"step, median of {args.repeats} x {args.steps} steps"
    )
    print(f"  env step           {1e6 * t_env:9.1f} µs   ({1 / t_env:8.0f} steps/s)")
    print(f"  its substeps alone {1e6 * t_sub:9.1f} µs   -> env/substeps = {t_env / t_sub:.3f}")
    print(f"  CartPole-v1 step   {1e6 * t_cart:9.1f} µs   -> UCPR/CartPole = {t_env / t_cart:.0f}x")
    env.close()
    cart.close()


if __name__ == "__main__":
    main()
