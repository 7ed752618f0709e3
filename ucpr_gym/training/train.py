"""Train an SB3 agent on a UCPR environment from an rl-zoo3-style hyperparameter YAML.

    ucpr train --env UCPR-v0 --algo ppo [--config FILE] [-n N] [--seed S]
        [-f runs] [--n-envs K] [--vec-env {native,dummy,subproc}] [--env-kwargs key=value ...]
        [--eval-freq N] [--eval-episodes N] [--resume RUN_DIR_OR_MODEL]

(``python -m agents.train ...`` in a repository checkout.) Each run writes
``<log-folder>/<algo>/<env>_<k>/``: ``model.zip``, ``vecnormalize.pkl`` (when normalising),
``config.yml`` (the resolved settings and ``n_timesteps_trained``, the steps actually taken:
PPO rounds ``-n`` up to whole rollouts of ``n_steps × n_envs``), ``command.txt``,
``evaluations.npz`` and ``best_model.zip`` (EvalCallback), ``checkpoints/``, Monitor CSVs in
``monitor/`` and TensorBoard logs in ``tb/``. Training seeds are ``seed … seed+n_envs−1``; the
EvalCallback uses ``seed + 1000``; ``ucpr evaluate`` defaults to held-out seeds from 10,000.
"""

from __future__ import annotations

import shlex
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import yaml

from ucpr_gym.cli.command import CliError, ErrorParser, positive_int, run_guarded
from ucpr_gym.training.factory import (
    ALGOS,
    VEC_ENVS,
    algo_class,
    check_env_id,
    default_config_path,
    load_hyperparams,
    make_env_fn,
    next_run_dir,
    parse_env_kwargs,
    require_extra,
    vec_env_class,
)
from ucpr_gym.training.native_vec import NATIVE, default_vec_env, make_native_vec_env

__all__ = ["main", "train"]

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


def build_parser(prog: str = "ucpr train") -> ErrorParser:
    """The command-line options of :func:`train` (shared by ``ucpr train``)."""
    parser = ErrorParser(prog=prog, description=__doc__.splitlines()[0])
    parser.add_argument("--env", required=True, help="environment id: UCPR-v0 or UCPR-Masts-v0")
    parser.add_argument("--algo", required=True, help=f"SB3 algorithm: {', '.join(ALGOS)}")
    parser.add_argument(
        "--config",
        type=Path,
        default=None,
        help="hyperparameter YAML (default: the shipped configs/agents/<algo>_<task>.yaml)",
    )
    parser.add_argument(
        "-n",
        "--n-timesteps",
        type=positive_int,
        default=None,
        help="environment steps to train (default: the config's n_timesteps); PPO rounds up to "
        "whole rollouts of n_steps × n_envs (-n 2000 trains 2048 steps with ppo_ucpr.yaml), "
        "off-policy algorithms to a multiple of n_envs; config.yml records both numbers",
    )
    parser.add_argument(
        "--seed", type=int, default=0, help="training seeds are seed … seed+n_envs−1"
    )
    parser.add_argument(
        "-f", "--log-folder", type=Path, default=Path("runs"), help="root of the run folders"
    )
    parser.add_argument(
        "--n-envs",
        type=positive_int,
        default=None,
        help="parallel training envs (default: the config's n_envs, else 1)",
    )
    parser.add_argument(
        "--vec-env",
        choices=(NATIVE, *VEC_ENVS),
        default=None,
        help="native: the env id's batched backend (its vector_entry_point) through the SB3 "
        "adapter; dummy: all envs in this process; subproc: one process per env (default: "
        "native where the env id has a batched backend and no residual_on, else dummy)",
    )
    parser.add_argument(
        "--env-kwargs",
        nargs="*",
        default=None,
        metavar="KEY=VALUE",
        help="environment arguments, values parsed as YAML (e.g. speed=4); they override the "
        "config's env_kwargs (default: none)",
    )
    parser.add_argument(
        "--eval-freq", type=int, default=10_000, help="evaluate every N steps (0: off)"
    )
    parser.add_argument(
        "--eval-episodes",
        type=positive_int,
        default=5,
        help="episodes per evaluation (seeds from seed+1000)",
    )
    parser.add_argument(
        "--resume",
        type=Path,
        default=None,
        help="continue training a saved run folder or model.zip (default: a new model)",
    )
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.add_argument("-v", "--verbose", type=int, default=0, help="SB3 verbosity (0, 1, 2)")
    return parser


def main(argv: Sequence[str] | None = None, prog: str = "ucpr train") -> int:
    """Run the command with ``argv`` (default ``sys.argv[1:]``); returns the exit code."""
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser(prog)
    args = parser.parse_args(argv)
    command = shlex.join([*prog.split(), *argv])

    def body() -> int:
        run = train(
            args.env,
            args.algo,
            args.config,
            args.n_timesteps,
            args.seed,
            args.log_folder,
            args.n_envs,
            args.vec_env,
            parse_env_kwargs(args.env_kwargs),
            args.eval_freq,
            args.eval_episodes,
            args.resume,
            not args.no_progress,
            args.verbose,
            command,
        )
        _print_done(run)
        return 0

    return run_guarded(body, parser.prog)


def _print_done(run: Path) -> None:
    cfg = yaml.safe_load((run / "config.yml").read_text())
    asked, taken = cfg["n_timesteps"], cfg["n_timesteps_trained"]
    note = "" if asked == taken else f" (asked for {asked}; PPO trains whole rollouts)"
    if asked != taken and cfg["algo"] != "ppo":
        note = f" (asked for {asked}; steps come in multiples of n_envs)"
    print(f"trained {taken} steps{note}; run saved to {run}")


if __name__ == "__main__":
    sys.exit(main())
