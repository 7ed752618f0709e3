"""Training throughput of each framework (SB3, SBX) and algorithm side by side in one run, on
``UCPR-v0``'s batched backend, torch at one thread (as ``ucpr train`` sets it).

    python benchmarks/bench_learners.py [--rollouts 2] [--off-envs 16] [--off-steps 4096]
        [--repeats 3] [--algos ppo,sac,tqc,crossq,recurrent_ppo]

Each case builds what ``ucpr train`` builds (``VecNormalize`` over the native vector env, the
algorithm from its shipped config via ``load_hyperparams``) and runs ``learn`` once to warm up
(JAX compiles its update there; off-policy learners fill ``learning_starts`` there), then
``--repeats`` more times, continuing the same model. PPO: ``configs/agents/ppo_ucpr_demo.yaml``
(16 robots × 512 steps, batch 256, 10 epochs), ``--rollouts`` rollouts per timing. SAC, TQC
(sb3-contrib for SB3) and CrossQ (SBX only): their ``<algo>_ucpr.yaml`` on ``--off-envs``
robots (one gradient step per batch of robots), ``--off-steps`` env steps per timing. Prints
the median env steps/s of each case and the SBX/SB3 ratio. RecurrentPPO (sb3-contrib, SB3
only): ``recurrent_ppo_ucpr.yaml`` (16 robots × 512 steps, a 64-unit LSTM), timed as PPO.
JAX runs with its own default threads (its CPU backend).
"""

from __future__ import annotations

import argparse
import statistics
import time
from typing import Any

from ucpr_gym.config_io import CONFIG_DIR
from ucpr_gym.training.sb3.factory import FRAMEWORK_ALGOS, algo_class, load_hyperparams

ENV_ID = "UCPR-v0"
CONFIGS = {
    "ppo": "ppo_ucpr_demo.yaml",
    "sac": "sac_ucpr.yaml",
    "tqc": "tqc_ucpr.yaml",
    "crossq": "crossq_ucpr.yaml",
    "recurrent_ppo": "recurrent_ppo_ucpr.yaml",
}
#: The on-policy learners (timed in whole rollouts).
_ON_POLICY = ("ppo", "recurrent_ppo")
#: Config keys ``ucpr train`` consumes itself (not the algorithm's arguments).
_RUN_KEYS = ("n_timesteps", "n_envs", "normalize", "policy", "env_kwargs", "frame_stack")


def _model(framework: str, algo: str, n_envs: int | None, seed: int = 0) -> tuple[Any, int]:
    """The model ``ucpr train`` would build (without callbacks or run folder), its n_envs."""
    from stable_baselines3.common.vec_env import VecNormalize

    from ucpr_gym.training.sb3.vec_envs import make_native_vec_env

    _, hyper = load_hyperparams(CONFIG_DIR / "agents" / CONFIGS[algo], algo, ENV_ID, framework)
    n = int(n_envs if n_envs is not None else hyper.get("n_envs", 1))
    normalize = hyper.get("normalize") or {}
    venv = make_native_vec_env(ENV_ID, n, seed, hyper.get("env_kwargs") or {})
    venv = VecNormalize(venv, **{"norm_obs": True, "norm_reward": True, **dict(normalize)})
    kwargs = {k: v for k, v in hyper.items() if k not in _RUN_KEYS}
    policy = hyper.get("policy", "MlpPolicy")
    return algo_class(algo, framework)(policy, venv, seed=seed, verbose=0, **kwargs), n


def steps_per_s(framework: str, algo: str, args: argparse.Namespace) -> float:
    """Median env steps/s of ``args.repeats`` timed ``learn`` calls after a warm-up one."""
    if algo in _ON_POLICY:
        model, _ = _model(framework, algo, None)
        steps = args.rollouts * model.n_steps * model.n_envs
        warmup = model.n_steps * model.n_envs
    else:
        model, n = _model(framework, algo, args.off_envs)
        steps, warmup = args.off_steps, model.learning_starts + 64 * n
    model.learn(total_timesteps=warmup)
    rates = []
    for _ in range(args.repeats):
        start, t0 = model.num_timesteps, time.perf_counter()
        model.learn(total_timesteps=steps, reset_num_timesteps=False)
        rates.append((model.num_timesteps - start) / (time.perf_counter() - t0))
    model.get_env().close()
    return statistics.median(rates)


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--rollouts", type=int, default=2, help="PPO rollouts per timing")
    p.add_argument("--off-envs", type=int, default=16, help="robots of the off-policy learners")
    p.add_argument("--off-steps", type=int, default=4096, help="off-policy env steps per timing")
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--algos", default="ppo,sac,tqc,crossq,recurrent_ppo", help="comma-separated")
    args = p.parse_args(argv)
    import torch

    torch.set_num_threads(1)
    algos = args.algos.split(",")
    print(f"env steps/s on {ENV_ID} (batched), medians of {args.repeats}; torch 1 thread")
    print("| algo | SB3 | SBX | SBX/SB3 |\n|---|---|---|---|")
    for algo in algos:
        rate = {
            fw: steps_per_s(fw, algo, args) if algo in FRAMEWORK_ALGOS[fw] else None
            for fw in ("sb3", "sbx")
        }
        cells = [f"{r:,.0f}" if r is not None else "—" for r in rate.values()]
        ratio = f"{rate['sbx'] / rate['sb3']:.2f}×" if None not in rate.values() else "—"
        print(f"| {algo} | {cells[0]} | {cells[1]} | {ratio} |", flush=True)


if __name__ == "__main__":
    main()
