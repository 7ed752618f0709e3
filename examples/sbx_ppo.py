"""SBX (Stable Baselines Jax) PPO on the native batched ``UCPR-v0`` vector env.

SBX has SB3's API, so the batched env trains through the project's SB3 adapter unchanged:
``gymnasium.make_vec`` in same-step autoreset (``make_batched``), mapped onto SB3's ``VecEnv``
(``SB3VecEnvAdapter``), with ``VecMonitor`` and ``VecNormalize`` on top. One line per PPO
iteration (steps/s, mean episodic return of the last episodes), then one deterministic
episode of the trained policy on ``gymnasium.make("UCPR-v0")``.

    pip install 'jax[cpu]' sbx-rl     # or: pip install -e '.[train,jax]'
    python examples/sbx_ppo.py --total-timesteps 50000
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import numpy as np
from sbx import PPO
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.vec_env import VecMonitor, VecNormalize

from ucpr_gym.integrations.sb3.adapter import SB3VecEnvAdapter, make_batched


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--num-envs", type=int, default=16, help="robots simulated in one batch")
    p.add_argument("--num-steps", type=int, default=512, help="steps per robot per rollout")
    p.add_argument("--total-timesteps", type=int, default=50_000)
    p.add_argument("--seed", type=int, default=0)
    args = p.parse_args(argv)
    for name in ("num_envs", "num_steps", "total_timesteps"):
        if getattr(args, name) < 1:
            p.error(f"--{name.replace('_', '-')} must be >= 1, got {getattr(args, name)}")
    return args


class PrintIterations(BaseCallback):
    """One line per rollout: iteration, steps so far, steps/s, last episodes' mean return."""

    def _on_training_start(self) -> None:
        self.start, self.iteration = time.perf_counter(), 0

    def _on_rollout_end(self) -> None:
        self.iteration += 1
        sps = self.num_timesteps / (time.perf_counter() - self.start)
        returns = [ep["r"] for ep in self.model.ep_info_buffer]
        ret = f" return={np.mean(returns):.2f}" if returns else ""
        print(f"iteration={self.iteration} global_step={self.num_timesteps} sps={sps:.0f}"
              f" episodes={len(returns)}{ret}", flush=True)  # fmt: skip

    def _on_step(self) -> bool:
        return True


def main(argv: list[str] | None = None) -> None:
    args = parse_args(argv)
    venv = SB3VecEnvAdapter(make_batched("UCPR-v0", args.num_envs))
    venv = VecNormalize(VecMonitor(venv), gamma=0.98)
    venv.seed(args.seed)
    batch = args.num_envs * args.num_steps
    model = PPO(
        "MlpPolicy",
        venv,
        n_steps=args.num_steps,
        batch_size=min(256, batch),
        gamma=0.98,
        learning_rate=3e-4,
        policy_kwargs={"net_arch": [64, 64], "log_std_init": -2.0},
        seed=args.seed,
    )
    model.learn(total_timesteps=args.total_timesteps, callback=PrintIterations())

    env = gym.make("UCPR-v0")  # one deterministic episode, observations normalised as trained
    obs, _ = env.reset(seed=10_000 + args.seed)
    total, done = 0.0, False
    while not done:
        action, _ = model.predict(venv.normalize_obs(obs), deterministic=True)
        obs, reward, terminated, truncated, info = env.step(action)
        total, done = total + float(reward), terminated or truncated
    rms_mm = 1e3 * info["rms_tracking_error_m"]
    print(f"deterministic episode: return={total:.2f} rms_tracking_error_mm={rms_mm:.3f}")


if __name__ == "__main__":
    main()
