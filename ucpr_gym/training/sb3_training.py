"""One SB3 training run: the vector envs (native, dummy or subproc; VecNormalize), the model
(new or resumed), checkpoint and evaluation callbacks, and the run folder it saves.

The command line (``ucpr train``) and the run folder's layout are in
:mod:`ucpr_gym.training.train`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml

from ucpr_gym.cli.command import CliError
from ucpr_gym.training.factory import (
    algo_class,
    check_env_id,
    default_config_path,
    load_hyperparams,
    make_env_fn,
    next_run_dir,
    require_extra,
    vec_env_class,
)
from ucpr_gym.training.native_vec import NATIVE, default_vec_env, make_native_vec_env

__all__ = ["EVAL_SEED_OFFSET", "train"]

EVAL_SEED_OFFSET = 1000


def _resolve_resume(path: Path) -> tuple[Path, Path | None]:
    path = Path(path)
    model = path / "model.zip" if path.is_dir() else path
    if not model.is_file():
        raise CliError(f"--resume: no model at {model}")
    vecnorm = model.parent / "vecnormalize.pkl"
    return model, vecnorm if vecnorm.is_file() else None


def _make_vec(
    env_id: str,
    env_kwargs: dict[str, Any],
    n_envs: int,
    seed: int,
    vec_env: str,
    monitor_dir: Path | None,
    residual_on: str | None = None,
):
    from stable_baselines3.common.env_util import make_vec_env

    if vec_env == NATIVE:
        return make_native_vec_env(env_id, n_envs, seed, env_kwargs, monitor_dir)
    return make_vec_env(
        lambda: make_env_fn(env_id, env_kwargs, residual_on),
        n_envs=n_envs,
        seed=seed,
        vec_env_cls=vec_env_class(vec_env, n_envs),
        monitor_dir=None if monitor_dir is None else str(monitor_dir),
    )


def train(
    env_id: str,
    algo: str,
    config: Path | None = None,
    n_timesteps: int | None = None,
    seed: int = 0,
    log_folder: Path = Path("runs"),
    n_envs: int | None = None,
    vec_env: str | None = None,
    env_kwargs: dict[str, Any] | None = None,
    eval_freq: int = 10_000,
    eval_episodes: int = 5,
    resume: Path | None = None,
    progress_bar: bool = True,
    verbose: int = 0,
    command: str = "",
) -> Path:
    """Train and save one run; returns its folder. Bad input raises CliError/ValueError.

    ``config.yml`` records ``n_timesteps`` (asked) and ``n_timesteps_trained`` (taken: PPO
    collects whole rollouts of ``n_steps × n_envs``, off-policy algorithms steps of ``n_envs``).

    ``vec_env=None`` picks ``native`` (the batched backend) where the env id has one and no
    ``residual_on`` is set, else ``dummy``; the evaluation env is then batched too (one env).
    """
    check_env_id(env_id)
    require_extra(("stable_baselines3", "torch"))
    import torch
    from stable_baselines3.common.callbacks import CheckpointCallback, EvalCallback
    from stable_baselines3.common.vec_env import VecNormalize

    torch.set_num_threads(1)  # small MLPs: threads only contend with the simulator processes
    cls = algo_class(algo)
    config = default_config_path(algo, env_id) if config is None else Path(config)
    raw, hyper = load_hyperparams(config, algo, env_id)
    kwargs = {**hyper.pop("env_kwargs", {}), **(env_kwargs or {})}
    residual_on = hyper.pop("residual_on", None)
    make_env_fn(env_id, kwargs, residual_on).close()  # bad kwargs fail before any folder exists
    total = int(n_timesteps if n_timesteps is not None else hyper.pop("n_timesteps"))
    hyper.pop("n_timesteps", None)
    n_envs = int(n_envs if n_envs is not None else hyper.pop("n_envs", 1))
    hyper.pop("n_envs", None)
    normalize = hyper.pop("normalize", False)
    norm_kwargs = normalize if isinstance(normalize, dict) else {}
    policy = hyper.pop("policy", "MlpPolicy")
    noise_type, noise_std = hyper.pop("noise_type", None), hyper.pop("noise_std", 0.1)
    resume_model, resume_norm = _resolve_resume(resume) if resume is not None else (None, None)
    vec_env = default_vec_env(env_id, residual_on) if vec_env is None else vec_env
    if vec_env == NATIVE:
        if residual_on is not None:
            raise CliError("--vec-env native cannot apply residual_on; use dummy or subproc")
        make_native_vec_env(env_id, 1, None, kwargs).close()  # fails before any folder exists

    run = next_run_dir(Path(log_folder) / algo, env_id)
    venv = _make_vec(env_id, kwargs, n_envs, seed, vec_env, run / "monitor", residual_on)
    eval_vec = NATIVE if vec_env == NATIVE else "dummy"
    eval_env = _make_vec(env_id, kwargs, 1, seed + EVAL_SEED_OFFSET, eval_vec, None, residual_on)
    if normalize:
        if resume_norm is not None:
            venv = VecNormalize.load(str(resume_norm), venv)
        else:
            venv = VecNormalize(venv, **{"norm_obs": True, "norm_reward": True, **norm_kwargs})
        eval_env = VecNormalize(
            eval_env,
            training=False,
            norm_reward=False,
            **{k: v for k, v in norm_kwargs.items() if k not in ("norm_reward",)},
        )
    if noise_type is not None:
        import numpy as np
        from stable_baselines3.common.noise import NormalActionNoise

        if noise_type != "normal":
            raise CliError(f"{config}: noise_type {noise_type!r} not supported (use 'normal')")
        dim = venv.action_space.shape[0]
        hyper["action_noise"] = NormalActionNoise(np.zeros(dim), noise_std * np.ones(dim))
    if resume_model is not None:
        model = cls.load(str(resume_model), env=venv, tensorboard_log=str(run / "tb"))
        if model.observation_space != venv.observation_space:
            raise CliError(f"--resume: model {resume_model} was trained on other spaces")
    else:
        model = cls(
            policy, venv, seed=seed, verbose=verbose, tensorboard_log=str(run / "tb"), **hyper
        )
    callbacks = [
        CheckpointCallback(
            save_freq=max(50_000 // n_envs, 1),
            save_path=str(run / "checkpoints"),
            name_prefix="model",
            save_vecnormalize=bool(normalize),
        )
    ]
    if eval_freq > 0:
        callbacks.append(
            EvalCallback(
                eval_env,
                best_model_save_path=str(run),
                log_path=str(run),
                eval_freq=max(eval_freq // n_envs, 1),
                n_eval_episodes=eval_episodes,
                deterministic=True,
                verbose=verbose,
            )
        )
    resolved = {
        "env": env_id,
        "algo": algo,
        "config": str(config),
        "seed": seed,
        "n_timesteps": total,
        "n_envs": n_envs,
        "vec_env": vec_env,
        "env_kwargs": kwargs,
        "residual_on": residual_on,
        "eval_freq": eval_freq,
        "eval_episodes": eval_episodes,
        "resumed_from": None if resume_model is None else str(resume_model),
        "hyperparams": raw,
    }
    (run / "config.yml").write_text(yaml.safe_dump(resolved, sort_keys=False))
    (run / "command.txt").write_text((command or "ucpr_gym.training.train.train(...)") + "\n")
    start = model.num_timesteps if resume_model is not None else 0
    try:
        model.learn(
            total_timesteps=total,
            callback=callbacks,
            progress_bar=progress_bar,
            reset_num_timesteps=resume_model is None,
            tb_log_name=algo,
        )
        model.save(str(run / "model.zip"))
        if normalize:
            venv.save(str(run / "vecnormalize.pkl"))
        resolved["n_timesteps_trained"] = int(model.num_timesteps - start)
        (run / "config.yml").write_text(yaml.safe_dump(resolved, sort_keys=False))
    finally:
        venv.close()
        eval_env.close()
    return run
