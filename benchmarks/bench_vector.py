"""Batched backend throughput: env-steps/s of ``gymnasium.make_vec(id, num_envs=N)`` against the
PyBullet env, ``make_vec(..., "sync")`` and ``"async"`` (same run); PPO fps on it against 4
``SubprocVecEnv`` PyBullet envs (same run); peak RSS of a process holding N = 1024.

    python benchmarks/bench_vector.py [--quick] [--ids UCPR-v0,UCPR-Masts-v0,UCPR-Masts-v1]
        [--n 1,16,64,256,1024] [--repeats 3] [--no-ppo] [--no-rss]

Random actions; an ended episode is reset inside the timed loop (same-step autoreset for the
vector envs, so every counted step is a physics step; a ``UCPR-Masts-v1`` step is a decision).
Medians of ``--repeats`` runs, the configurations interleaved within each repeat; "reset ms"
is the time of a seeded ``reset()`` of the whole env divided by its sub-envs. "per core ×"
divides each rate by the cores it can use (async: min(4, cpus); the others 1) and by the
single env's rate. PPO: SB3 defaults and ``MlpPolicy``, except ``n_steps = 8192 / n_envs`` so
both collect the same 8192-sample rollouts and do the same gradient work. An id without a
``vector_entry_point`` skips its batched rows.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode

import ucpr_gym

ROLLOUT = 8192  # SB3's default PPO rollout on 4 envs: n_steps 2048 x 4


def _has_batched(env_id: str) -> bool:
    return gym.spec(env_id).vector_entry_point is not None


def _actions(space: gym.Space, shape: tuple[int, ...], seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return rng.uniform(space.low, space.high, (*shape, *space.shape)).astype(space.dtype)


class _Case:
    """One configuration: builds its env once; ``rate()`` times ``steps`` steps of it."""

    def __init__(self, label: str, env_id: str, n: int, mode: str | None, steps: int, cores: int):
        self.label, self.n, self.steps, self.cores = label, n, steps, cores
        if mode is None:
            self.env: Any = gym.make(env_id)
            space = self.env.action_space
        else:
            kwargs: dict[str, Any] = {"num_envs": n, "vectorization_mode": mode}
            if mode != "vector_entry_point":
                kwargs["vector_kwargs"] = {"autoreset_mode": AutoresetMode.SAME_STEP}
            else:
                kwargs["autoreset_mode"] = AutoresetMode.SAME_STEP  # as SB3's adapter runs it
            self.env = gym.make_vec(env_id, **kwargs)
            space = self.env.single_action_space
        self.vector = mode is not None
        self.actions = _actions(space, (steps, n) if self.vector else (steps,), 0)
        self.rates: list[float] = []
        self.resets_s: list[float] = []  # reset time per sub-env

    def rate(self, seed: int) -> float:
        env = self.env
        t0 = time.perf_counter()
        env.reset(seed=seed)
        self.resets_s.append((time.perf_counter() - t0) / self.n)
        t0 = time.perf_counter()
        if self.vector:
            for a in self.actions:
                env.step(a)
        else:
            for a in self.actions:
                _, _, term, trunc, _ = env.step(a)
                if term or trunc:
                    env.reset()
        rate = self.steps * self.n / (time.perf_counter() - t0)
        self.rates.append(rate)
        return rate

    def close(self) -> None:
        self.env.close()


def throughput(env_id: str, ns: list[int], repeats: int, single_steps: int, env_steps: int):
    """Print the steps/s table of ``env_id``; returns the single env's median steps/s."""
    async_cores = min(4, os.cpu_count() or 1)
    cases = [
        _Case("PyBullet gym.make", env_id, 1, None, single_steps, 1),
        _Case("make_vec sync", env_id, 4, "sync", max(single_steps // 4, 10), 1),
        _Case("make_vec async", env_id, 4, "async", max(single_steps // 4, 10), async_cores),
    ]
    batched = _has_batched(env_id)
    if batched:
        for n in ns:
            steps = int(np.clip(env_steps // n, 10, 2000))
            cases.append(_Case("batched make_vec", env_id, n, "vector_entry_point", steps, 1))
    else:
        print(
            f"{env_id}: no vector_entry_point (no batched backend registered): batched rows skipped"
        )
    try:
        for case in cases:  # warm-up: first reset, imports, caches
            case.env.reset(seed=0)
        for r in range(repeats):
            for case in cases:
                case.rate(seed=100 * r + 1)
    finally:
        for case in cases:
            case.close()
    single = float(np.median(cases[0].rates))
    print(f"\n{env_id}: env-steps/s, median of {repeats} (random actions)")
    print(
        f"  {'backend':<20} {'N':>5} {'env-steps/s':>12} {'cores':>6} {'per core ×':>11} "
        f"{'reset ms':>9}"
    )
    for case in cases:
        med = float(np.median(case.rates))
        reset_ms = float(np.median(case.resets_s)) * 1e3
        print(
            f"  {case.label:<20} {case.n:>5} {med:>12,.0f} {case.cores:>6} "
            f"{med / case.cores / single:>11.1f} {reset_ms:>9.2f}"
        )
    return single


def ppo_fps(env_id: str, n_batched: int, total: int) -> None:
    """PPO fps on 4 SubprocVecEnv PyBullet envs and on the batched env via the SB3 adapter."""
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import SubprocVecEnv, VecMonitor

    from ucpr_gym.integrations.sb3.adapter import SB3VecEnvAdapter, make_batched

    if not _has_batched(env_id):
        print(f"{env_id}: no vector_entry_point: PPO comparison skipped")
        return
    torch.set_num_threads(1)
    subproc = make_vec_env(
        lambda: gym.make(f"ucpr_gym:{env_id}"), n_envs=4, seed=0, vec_env_cls=SubprocVecEnv
    )
    adapter = SB3VecEnvAdapter(make_batched(env_id, n_batched))
    adapter.seed(0)
    rows = [
        ("4 SubprocVecEnv PyBullet", 4, subproc),
        ("batched via SB3VecEnvAdapter", n_batched, VecMonitor(adapter)),
    ]
    fps, trained = [], []
    for _, n, venv in rows:
        model = PPO("MlpPolicy", venv, n_steps=max(ROLLOUT // n, 1), seed=0, device="cpu")
        t0 = time.perf_counter()
        model.learn(total_timesteps=total)
        fps.append(model.num_timesteps / (time.perf_counter() - t0))
        trained.append(model.num_timesteps)
        venv.close()
    print(f"\n{env_id}: PPO (SB3 defaults, MlpPolicy, rollouts of {ROLLOUT} samples)")
    for (label, n, _), f, k in zip(rows, fps, trained, strict=True):
        print(f"  {label:<30} n_envs={n:<5} {k:>7} steps {f:>8,.0f} steps/s   ×{f / fps[0]:.1f}")


RSS_CAP_GIB = 4  # the child's address-space limit: a runaway fails alone, not the machine

_RSS_CODE = """
import resource, sys
cap = int(float(sys.argv[3]) * 2**30)
resource.setrlimit(resource.RLIMIT_AS, (cap, cap))
import gymnasium as gym, numpy as np
import ucpr_gym
env = gym.make_vec(sys.argv[1], num_envs=int(sys.argv[2]), vectorization_mode="vector_entry_point")
env.reset(seed=0)
rng = np.random.default_rng(0)
space = env.single_action_space
for _ in range(20):
    env.step(rng.uniform(space.low, space.high, (env.num_envs, *space.shape)).astype(space.dtype))
try:
    with open("/proc/self/status") as fh:
        now = next(int(line.split()[1]) for line in fh if line.startswith("VmRSS:"))
except (OSError, StopIteration):
    now = -1
print(now, resource.getrusage(resource.RUSAGE_SELF).ru_maxrss)
"""


def peak_rss(env_id: str, n: int) -> None:
    """Peak RSS (ru_maxrss) of a fresh process holding N batched robots, and of N = 1."""
    if not _has_batched(env_id):
        print(f"{env_id}: no vector_entry_point: RSS skipped")
        return
    kib = {}
    for k in (1, n):
        out = subprocess.run(
            [sys.executable, "-c", _RSS_CODE, env_id, str(k), str(RSS_CAP_GIB)],
            env={**os.environ, "PYTHONPATH": os.pathsep.join(p for p in sys.path if p)},
            capture_output=True,
            text=True,
        )
        if out.returncode != 0:
            last = (out.stderr.strip().splitlines() or ["no message"])[-1]
            print(
                f"\n{env_id}: N = {k} failed under a {RSS_CAP_GIB} GiB address-space cap "
                f"(exit {out.returncode}): {last}"
            )
            return
        kib[k] = [int(v) for v in out.stdout.split()[-2:]]
    print(
        f"\n{env_id}: peak RSS with N = {n}: {kib[n][1] / 1024:.0f} MiB, "
        f"{kib[n][0] / 1024:.0f} MiB after 20 steps (N = 1: peak {kib[1][1] / 1024:.0f} MiB, "
        f"{kib[1][0] / 1024:.0f} MiB after 20 steps)"
    )


def _ints(text: str) -> list[int]:
    try:
        values = [int(v) for v in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected comma-separated integers, got {text!r}"
        ) from None
    if any(v <= 0 for v in values):
        raise argparse.ArgumentTypeError(f"expected integers > 0, got {text!r}")
    return values


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--ids", default=",".join(ucpr_gym.ENV_IDS), help="comma-separated ids")
    parser.add_argument(
        "--n", type=_ints, default=None, help="batched N (default 1,16,64,256,1024)"
    )
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--quick", action="store_true", help="fewer steps, N=1,16,256, PPO 8192")
    parser.add_argument("--ppo-steps", type=int, default=None, help="default 20480 (quick: 8192)")
    parser.add_argument("--ppo-n-envs", type=int, default=64, help="batched envs for PPO")
    parser.add_argument("--no-ppo", action="store_true")
    parser.add_argument("--no-rss", action="store_true")
    args = parser.parse_args(argv)
    ids = [i.strip() for i in args.ids.split(",") if i.strip()]
    unknown = [i for i in ids if i not in gym.registry]
    if unknown:
        parser.error(f"unknown id(s) {unknown}; registered UCPR ids: {', '.join(ucpr_gym.ENV_IDS)}")
    ns = args.n or ([1, 16, 256] if args.quick else [1, 16, 64, 256, 1024])
    single_steps = 300 if args.quick else 1000
    env_steps = 10_000 if args.quick else 50_000
    ppo_steps = args.ppo_steps or (ROLLOUT if args.quick else 20_480)
    load = os.getloadavg()
    print(
        f"bench_vector: {os.cpu_count()} cpus, load average {load[0]:.2f} / {load[1]:.2f} / "
        f"{load[2]:.2f} (1/5/15 min) at start"
    )
    for env_id in ids:
        throughput(env_id, ns, args.repeats, single_steps, env_steps)
        if not args.no_ppo:
            ppo_fps(env_id, args.ppo_n_envs, ppo_steps)
        if not args.no_rss:
            peak_rss(env_id, 1024)
    print(f"\nload average at the end: {os.getloadavg()[0]:.2f} (1 min)")


if __name__ == "__main__":
    main()
