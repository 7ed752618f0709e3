"""Can a residual on the cascade express and infer the oracle's correction? A linear probe.

    python scripts/ucpr_residual_probe.py [--fit-seeds 0-59] [--seeds 5000-5019]
        [--history 1,4,16,48]

Runs the ``cascade`` on ``UCPR-v0`` (PyBullet, default kwargs) on validation seeds and records
at every step the observation the policy saw, the cascade's correction δ_c after its action
and the privileged oracle's correction δ* for that step (the feedforward of the episode's true
parameters, :func:`ucpr_gym.baselines.oracle.oracle_corrections`). The gap y = δ* − δ_c is
what a residual would have to add. Prints

- the gap's RMS and its share beyond one rate-limited step (``max_correction_rate_m_s · dt``,
  the most a residual of scale 1 can shift the cascade's correction by: the cascade moves δ
  to its own target every step, so a residual's rate becomes an offset of at most one step);
- ridge regressions of y on the last H observations stacked (fitted on the training seeds
  ``--fit-seeds``, scored on the validation seeds ``--seeds``): the RMS of y left unexplained
  for each H. A history
  that explains much more than one frame is what frame stacking would give a policy;
- with ``--with-offsets``, the same fits with the episode's *true* mast offsets (privileged,
  six numbers) and their products with the loop phase and the look-ahead entries appended to
  every row: how much of the gap a policy that identified the calibration exactly could
  explain linearly.

Training and validation seeds only (never the held-out 10000+).
"""

from __future__ import annotations

import argparse

import gymnasium as gym
import numpy as np

import ucpr_gym  # noqa: F401  (registers the ids)
from ucpr_gym.baselines.oracle import oracle_corrections
from ucpr_gym.baselines.tracking import CascadeController
from ucpr_gym.seeds import seed_range_below_held_out
from ucpr_gym.training.sb3.regression import ridge_weights

RIDGE = 1e-3


def _seeds(text: str, flag: str = "--seeds") -> list[int]:
    return seed_range_below_held_out(text, flag)


def record(env: gym.Env, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Observations (steps, obs) before each action and gaps δ* − δ_c (steps, 3) after it."""
    obs, info = env.reset(seed=seed)
    base = env.unwrapped
    target = oracle_corrections(base)
    ctrl = CascadeController.for_env(env)
    ctrl.reset()
    rows, gaps = [], []
    k, done = 0, False
    while not done:
        rows.append(obs)
        obs, _, terminated, truncated, info = env.step(ctrl.act(obs, info))
        k = min(k + 1, len(target) - 1)
        gaps.append(target[k] - np.asarray(info["correction_m"]))
        done = terminated or truncated
    return np.asarray(rows, float), np.asarray(gaps, float)


def offset_features(env: gym.Env, obs: np.ndarray) -> np.ndarray:
    """(steps, 6 + 6·8): the episode's true mast angle and height offsets (scaled to O(1):
    mrad, mm) and their products with the phase (sin, cos and their doubles) and the four
    look-ahead entries of x and y of each observation row (named by the env)."""
    base = env.unwrapped
    d = base.domain
    theta = np.r_[d.mast_angle_offset_rad * 1e3, d.mast_height_offset_m * 1e3]
    names = list(base.observation_names)
    s, c = obs[:, names.index("phase_sin")], obs[:, names.index("phase_cos")]
    look = [obs[:, names.index(f"lookahead_{h}s_{a}")] for h in ("0.1", "0.3") for a in "xy"]
    geometry = np.stack([s, c, 2 * s * c, c * c - s * s, *look], axis=1)
    products = (theta[None, :, None] * geometry[:, None, :]).reshape(len(obs), -1)
    return np.c_[np.repeat(theta[None], len(obs), axis=0), products]


def stack(obs: np.ndarray, history: int) -> np.ndarray:
    """Rows of the last ``history`` observations (the first repeated before the start)."""
    pad = np.concatenate([np.repeat(obs[:1], history - 1, axis=0), obs])
    return np.concatenate([pad[i : i + len(obs)] for i in range(history)], axis=1)


def ridge_rms(xs: list[np.ndarray], ys: list[np.ndarray], fit: int) -> float:
    """RMS of y − ŷ on the episodes after the first ``fit``, for a ridge fit on those."""
    x_fit, y_fit = np.concatenate(xs[:fit]), np.concatenate(ys[:fit])
    mu, sd = x_fit.mean(0), x_fit.std(0) + 1e-9
    w = ridge_weights((x_fit - mu) / sd, y_fit, RIDGE)
    x_te, y_te = np.concatenate(xs[fit:]), np.concatenate(ys[fit:])
    pred = np.c_[(x_te - mu) / sd, np.ones(len(x_te))] @ w
    return float(np.sqrt(np.mean(np.sum((y_te - pred) ** 2, axis=1))))


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fit-seeds", default="0-59", help="training seeds the ridge is fitted on")
    parser.add_argument("--seeds", default="5000-5019", help="validation seeds it is scored on")
    parser.add_argument("--history", default="1,4,16,48", help="stacked frames to compare")
    parser.add_argument(
        "--with-offsets",
        action="store_true",
        help="also fit with the true mast offsets and their products with the path (privileged)",
    )
    args = parser.parse_args(argv)
    fit_seeds, seeds = _seeds(args.fit_seeds, "--fit-seeds"), _seeds(args.seeds)
    if set(fit_seeds) & set(seeds):
        raise SystemExit("--fit-seeds and --seeds must be disjoint")
    fit = len(fit_seeds)
    env = gym.make("UCPR-v0")
    data, extra = [], []
    for s in fit_seeds + seeds:
        obs, gaps = record(env, s)
        data.append((obs, gaps))
        extra.append(offset_features(env, obs) if args.with_offsets else None)
    env.close()
    step_m = env.unwrapped.max_correction_rate_m_s * env.unwrapped.dt
    y_all = np.concatenate([g for _, g in data[fit:]])
    norm = np.linalg.norm(y_all, axis=1)
    print(f"seeds {seeds[0]}-{seeds[-1]}, {len(y_all)} steps; one rate step {step_m * 1e3:.3f} mm")
    print(f"gap |δ* − δ_c|: RMS {np.sqrt(np.mean(norm**2)) * 1e3:.3f} mm, ", end="")
    print(f"max per axis {np.abs(y_all).max() * 1e3:.3f} mm, ", end="")
    print(f"axis entries beyond one step {np.mean(np.abs(y_all) > step_m):.1%}")
    ys = [g for _, g in data]
    y_te = np.concatenate(ys[fit:])
    rms0 = float(np.sqrt(np.mean(np.sum(y_te**2, axis=1))))
    print(f"held-out gap RMS (no model) {rms0 * 1e3:.4f} mm")
    for h in (int(v) for v in args.history.split(",")):
        variants = [("", [stack(o, h) for o, _ in data])]
        if args.with_offsets:
            rows = [np.c_[stack(o, h), x] for (o, _), x in zip(data, extra, strict=True)]
            variants.append((" + true offsets", rows))
        for label, xs in variants:
            rms = ridge_rms(xs, ys, fit)
            print(
                f"history {h:3d}{label}: unexplained {rms * 1e3:.4f} mm "
                f"({1 - (rms / rms0) ** 2:.1%} of var)"
            )


if __name__ == "__main__":
    main()
