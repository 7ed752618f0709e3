"""One episode of random actions on ``UCPR-v0`` and on ``UCPR-Masts-v1`` (Gymnasium only).

Prints each episode's return, length and the metrics of the env's ``info`` contract
(docs/design.md §3): per-step ``tracking_error_m``, ``tensions_n``, ``n_slack`` and, on the
last step, ``rms_tracking_error_m`` (``UCPR-v0``), ``min_clearance_m``, ``n_collisions``
(``UCPR-Masts-v1``) and ``is_success``.

    python examples/random_rollout.py --seed 0
"""

from __future__ import annotations

import argparse

import gymnasium as gym
import numpy as np

import ucpr_gym  # noqa: F401  (registers the environments)

ENV_IDS = ("UCPR-v0", "UCPR-Masts-v1")


def rollout(env_id: str, seed: int) -> dict[str, float]:
    """Return, length and info metrics of one episode of uniformly random actions."""
    env = gym.make(env_id)
    env.action_space.seed(seed)
    env.reset(seed=seed)
    total, steps, errors, min_tension, slack = 0.0, 0, [], np.inf, 0
    min_clearance, collisions = np.inf, 0
    while True:
        _, reward, terminated, truncated, info = env.step(env.action_space.sample())
        total += float(reward)
        steps += 1
        # UCPR-Masts-v1: one step is a decision; its info has the max over its control steps.
        errors.append(info.get("max_tracking_error_m", info["tracking_error_m"]))
        min_tension = min(min_tension, float(np.min(info["tensions_n"])))
        slack += int(info["n_slack"])
        if "min_clearance_m" in info:
            min_clearance = min(min_clearance, float(info["min_clearance_m"]))
            collisions += int(info["n_collisions"])
        if terminated or truncated:
            break
    env.close()
    out = {
        "return": total,
        "length": steps,
        "terminated": bool(terminated),
        "max_tracking_error_m": float(np.max(errors)),
        "min_tension_n": min_tension,
        "n_slack": slack,
        "is_success": bool(info.get("is_success", False)),
    }
    if "rms_tracking_error_m" in info:
        out["rms_tracking_error_m"] = float(info["rms_tracking_error_m"])
    if np.isfinite(min_clearance):
        out["min_clearance_m"] = min_clearance
        out["n_collisions"] = collisions
    return out


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seed", type=int, default=0)
    args = p.parse_args(argv)
    for env_id in ENV_IDS:
        stats = rollout(env_id, args.seed)
        fields = " ".join(
            f"{k}={v:.6g}" if isinstance(v, float) else f"{k}={v}" for k, v in stats.items()
        )
        print(f"{env_id}: {fields}", flush=True)


if __name__ == "__main__":
    main()
