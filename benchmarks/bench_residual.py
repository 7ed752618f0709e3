"""PPO residual on the cascade (``residual_on: cascade``): the batched backend against the
PyBullet ``DummyVecEnv`` path it replaces, side by side in one run.

    python benchmarks/bench_residual.py [--native-envs 64] [--dummy-envs 4] [--rollouts 2]
        [--repeats 3]

Each measurement builds the VecEnv training builds (``VecNormalize`` over
``make_native_vec_env(..., residual_on="cascade")`` or a ``DummyVecEnv`` of
``make_env_fn(..., residual_on="cascade")``), and times ``PPO.learn`` with the
hyperparameters of ``configs/agents/ppo_ucpr_cascade.yaml`` for ``--rollouts`` rollouts of
4096 steps each (``n_steps = 4096 / n_envs``), and the env alone (zero residuals, the same
number of steps). Prints medians of ``--repeats`` alternating runs, in env steps/s.
"""

from __future__ import annotations

import argparse
import statistics
import time

ROLLOUT_STEPS = 4096


def _venv(kind: str, n_envs: int, seed: int):
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    from ucpr_gym.training.sb3.environments import make_env_fn
    from ucpr_gym.training.sb3.vec_envs import make_native_vec_env

    if kind == "native":
        venv = make_native_vec_env("UCPR-v0", n_envs, seed, {}, residual_on="cascade")
    else:
        venv = make_vec_env(
            lambda: make_env_fn("UCPR-v0", {}, "cascade"),
            n_envs=n_envs,
            seed=seed,
            vec_env_cls=DummyVecEnv,
        )
    return VecNormalize(venv, norm_obs=True, norm_reward=True, gamma=0.98)


def _time_env(kind: str, n_envs: int, steps: int) -> float:
    import numpy as np

    venv = _venv(kind, n_envs, 0)
    venv.reset()
    zeros = np.zeros((n_envs, 3), np.float32)
    t0 = time.perf_counter()
    for _ in range(steps // n_envs):
        venv.step(zeros)
    rate = (steps // n_envs) * n_envs / (time.perf_counter() - t0)
    venv.close()
    return rate


def _time_ppo(kind: str, n_envs: int, rollouts: int, hyper: dict) -> float:
    from stable_baselines3 import PPO

    venv = _venv(kind, n_envs, 0)
    model = PPO(
        hyper["policy"],
        venv,
        n_steps=ROLLOUT_STEPS // n_envs,
        seed=0,
        device="cpu",
        **hyper["rest"],
    )
    t0 = time.perf_counter()
    model.learn(rollouts * ROLLOUT_STEPS)
    rate = model.num_timesteps / (time.perf_counter() - t0)
    venv.close()
    return rate


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--native-envs", type=int, default=64)
    parser.add_argument("--dummy-envs", type=int, default=4)
    parser.add_argument("--rollouts", type=int, default=2)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    import torch

    import ucpr_gym  # noqa: F401
    from ucpr_gym.config_io import CONFIG_DIR
    from ucpr_gym.training.sb3.factory import load_hyperparams

    torch.set_num_threads(1)  # as agents.train
    _, res = load_hyperparams(CONFIG_DIR / "agents" / "ppo_ucpr_cascade.yaml", "ppo", "UCPR-v0")
    skip = {"n_timesteps", "residual_on", "n_envs", "normalize", "n_steps", "policy"}
    hyper = {"policy": res["policy"], "rest": {k: v for k, v in res.items() if k not in skip}}
    runs = {("native", args.native_envs): [], ("dummy", args.dummy_envs): []}
    env_runs = {key: [] for key in runs}
    for _ in range(args.repeats):
        for kind, n in runs:
            env_runs[kind, n].append(_time_env(kind, n, args.rollouts * ROLLOUT_STEPS))
            runs[kind, n].append(_time_ppo(kind, n, args.rollouts, hyper))
    print(
        f"PPO residual on cascade, UCPR-v0 defaults, {args.rollouts} rollouts of "
        f"{ROLLOUT_STEPS} steps, medians of {args.repeats}"
    )
    print("| vec env | n_envs | env alone [steps/s] | PPO.learn [steps/s] |")
    print("|---|---|---|---|")
    for (kind, n), rates in runs.items():
        env_rate = statistics.median(env_runs[kind, n])
        print(f"| {kind} | {n} | {env_rate:,.0f} | {statistics.median(rates):,.0f} |")
    (native, dummy) = (statistics.median(r) for r in runs.values())
    print(f"native / dummy PPO throughput: {native / dummy:.1f}x")


if __name__ == "__main__":
    main()
