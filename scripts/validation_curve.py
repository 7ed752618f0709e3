"""Learning curves on validation seeds: every checkpoint of UCPR-v0 run folders, batched backend.

    python scripts/validation_curve.py RUN [RUN ...] [--seed 100] [--episodes 20]

For each run folder (``agents.train`` output, ``checkpoints/model_<k>_steps.zip`` with its
``model_vecnormalize_<k>_steps.pkl``) prints, per checkpoint, the mean RMS tracking error and
tension ripple of the deterministic policy over ``--episodes`` robots seeded ``seed …``
(validation seeds: keep them below 10000, the held-out evaluation seeds), stepped together
on the batched backend with the run's ``env_kwargs`` and ``residual_on``; the first line is
the scripted base (zero action: the feedforward, or the ``residual_on`` controller alone).
The batched backend equals the PyBullet env step for step, and this is ~10× cheaper than
``agents.evaluate`` per checkpoint. Nothing is unpickled from the run folders: the checkpoints
load by :func:`ucpr_gym.training.sb3.model_zip.load_model`, their statistics by the restricted
unpickler of :mod:`ucpr_gym.training.sb3.normalization`.
"""

from __future__ import annotations

import argparse
import re
from pathlib import Path

import gymnasium as gym
import numpy as np

import ucpr_gym  # noqa: F401  (registers the ids)
from ucpr_gym.evaluation.pretrained import read_run_config


def _rollout(cfg: dict, seed: int, n: int, model=None, norm=None) -> tuple[float, float]:
    from ucpr_gym.training.sb3.vec_envs import make_native_vec_env

    kwargs = cfg.get("env_kwargs") or {}
    probe = gym.make(cfg["env"], **kwargs)
    steps = probe.spec.max_episode_steps
    probe.close()
    venv = make_native_vec_env(cfg["env"], n, seed, kwargs, residual_on=cfg.get("residual_on"))
    try:
        obs = venv.reset()
        sq, rate = np.zeros(n), np.zeros(n)
        for _ in range(steps):
            if model is None:
                action = np.zeros((n, *venv.action_space.shape), dtype=np.float32)
            else:
                z = obs if norm is None else norm(obs)
                action, _ = model.predict(z, deterministic=True)
            obs, _, _, infos = venv.step(action)
            sq += np.array([i["tracking_error_m"] for i in infos]) ** 2
            rate += np.array([np.mean(np.square(i["tension_rate_n_s"])) for i in infos])
    finally:
        venv.close()
    return float(np.mean(np.sqrt(sq / steps))), float(np.mean(np.sqrt(rate / steps)))


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", nargs="+", type=Path, help="run folders of agents.train")
    parser.add_argument("--seed", type=int, default=100, help="first validation seed")
    parser.add_argument("--episodes", type=int, default=20, help="robots (episodes) per point")
    args = parser.parse_args(argv)
    if not 0 <= args.seed <= 10_000 - args.episodes or args.episodes < 1:
        raise SystemExit("--seed/--episodes: validation seeds must lie in 0-9999")
    from stable_baselines3 import PPO

    from ucpr_gym.training.sb3.model_zip import load_model  # optional: stable_baselines3
    from ucpr_gym.training.sb3.normalization import (  # optional: stable_baselines3
        observation_normalization,
        read_normalization_file,
    )

    for run in args.runs:
        cfg = read_run_config(run / "config.yml")
        rms, ripple = _rollout(cfg, args.seed, args.episodes)
        base = cfg.get("residual_on") or "zero"
        print(f"{run}  {base} alone: RMS {rms * 1e3:.4f} mm, ripple {ripple:.2f} N/s")
        pattern = re.compile(r"model_(\d+)_steps\.zip$")
        found = [
            (int(m[1]), p) for p in run.glob("checkpoints/*.zip") if (m := pattern.search(p.name))
        ]
        for steps, zip_path in sorted(found):
            pkl = zip_path.with_name(f"model_vecnormalize_{steps}_steps.pkl")
            norm = observation_normalization(read_normalization_file(pkl))
            model = load_model(PPO, zip_path, hyperparams=cfg.get("hyperparams"))
            rms, ripple = _rollout(cfg, args.seed, args.episodes, model, norm)
            print(f"{run}  {steps:>9,} steps: RMS {rms * 1e3:.4f} mm, ripple {ripple:.2f} N/s")


if __name__ == "__main__":
    main()
