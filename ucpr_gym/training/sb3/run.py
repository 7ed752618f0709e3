"""One SB3 training run: the vector envs (native, dummy or subproc; VecNormalize), the model
(new or resumed), checkpoint and evaluation callbacks, and the run folder it saves.

The command line (``ucpr train``) and the run folder's layout are in :mod:`ucpr_gym.cli.train`.
Part of the ``train`` extra: imports stable-baselines3 and torch (``ucpr train`` imports it
once it has checked that they are installed).
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import torch
from stable_baselines3.common.callbacks import CheckpointCallback
from stable_baselines3.common.noise import NormalActionNoise
from stable_baselines3.common.vec_env import VecNormalize

from ucpr_gym.baselines import canonical_baseline_name
from ucpr_gym.config_io import ConfigError, dump_yaml
from ucpr_gym.durable import naming_file
from ucpr_gym.errors import CliError
from ucpr_gym.evaluation.pretrained import read_run_config, resolve_model_path
from ucpr_gym.training.options.asymmetric_policy import AsymmetricActorCriticPolicy
from ucpr_gym.training.options.curriculum import RandomizationCurriculum, check_curriculum
from ucpr_gym.training.options.history_encoder import with_history_frames
from ucpr_gym.training.options.privileged_vec import (
    PrivilegedObservation,
    check_asymmetric,
    save_asymmetric_actor,
)
from ucpr_gym.training.progress_callback import StderrProgressBar
from ucpr_gym.training.run_folders import StagedRunDir
from ucpr_gym.training.sb3.environments import check_env_starts
from ucpr_gym.training.sb3.factory import (
    DEFAULT_SAVE_FREQ,
    algo_class,
    check_algo,
    check_env_id,
    check_save_freq,
    default_config_path,
    error_reason,
    framework_of,
    load_hyperparams,
    require_extra,
)
from ucpr_gym.training.sb3.frame_stack import stack_vec_env
from ucpr_gym.training.sb3.model_zip import load_model
from ucpr_gym.training.sb3.native_vec import NATIVE, default_vec_env
from ucpr_gym.training.sb3.normalization import (
    NormStats,
    read_normalization,
    save_normalization,
    stats_of,
    vec_normalize,
)
from ucpr_gym.training.sb3.seeds import EVAL_SEED_OFFSET, MAX_SEED, check_seed
from ucpr_gym.training.sb3.vec_envs import check_n_envs, make_native_vec_env, make_vec
from ucpr_gym.training.sbx.loading import load_sbx_model
from ucpr_gym.training.task_metrics import TaskMetricsEvalCallback

__all__ = ["EVAL_SEED_OFFSET", "MAX_SEED", "train"]


def _resolve_resume(
    path: Path,
    algo: str,
    normalize: bool,
    residual_on: str | None = None,
    frame_stack: int = 1,
    framework: str = "sb3",
    asymmetric: bool = False,
) -> tuple[Path, NormStats | None]:
    """The model.zip to resume (a run folder, model.zip or ``pretrained:<name>``) and (when
    normalising) its run folder's statistics, read without running code from the folder.

    The run's ``config.yml`` (when there is one) must agree with the config in use on the
    algorithm, its framework (a run without ``framework`` is an sb3 run), the controller the
    policy is a residual on, the frames it sees and whether its critic reads the draw: a
    residual resumed as a plain policy would train silently on the wrong actions."""
    path = resolve_model_path(path)
    model = path / "model.zip" if path.is_dir() else path
    if not model.is_file():
        raise CliError(f"--resume: no model at {model}")
    cfg_file = model.parent / "config.yml"
    if cfg_file.is_file():
        try:
            saved = read_run_config(cfg_file)
        except ConfigError:
            saved = {}
        if saved.get("algo") is not None and saved["algo"] != algo:
            raise CliError(
                f"--resume: {model} is a {saved['algo']} model, not {algo} (--algo {saved['algo']})"
            )
        trained_with = saved.get("framework") or "sb3"
        if "algo" in saved and trained_with != framework:
            raise CliError(
                f"--resume: {model} is a {trained_with} run, not {framework} "
                f"(resume it with --framework {trained_with})"
            )
        run = (saved.get("residual_on"), int(saved.get("frame_stack") or 1))
        agrees = _same_base(run[0], residual_on) and run[1] == int(frame_stack)
        if "algo" in saved and not agrees:
            hint = f" (--config {saved['config']})" if saved.get("config") else ""
            raise CliError(
                f"--resume: {model} was trained with residual_on={run[0]!r}, frame_stack="
                f"{run[1]}; the config in use has residual_on={residual_on!r}, frame_stack="
                f"{int(frame_stack)}: pass the run's config{hint}"
            )
        if "algo" in saved and bool(saved.get("asymmetric_critic")) != asymmetric:
            raise CliError(
                f"--resume: {model} was trained with asymmetric_critic="
                f"{bool(saved.get('asymmetric_critic'))}; the config in use has {asymmetric}"
            )
    return model, read_normalization(model.parent) if normalize else None


def _same_base(saved: Any, in_use: str | None) -> bool:
    """Whether a run's recorded ``residual_on`` names the controller of the config in use
    (an alias, ``pid``, is the baseline it names: ``integral``)."""

    def canon(name: Any) -> Any:
        return canonical_baseline_name(name) if isinstance(name, str) else name

    return canon(saved) == canon(in_use)


def _load_model(
    cls: type, algo: str, env_id: str, model: Path, venv: Any, framework: str = "sb3"
) -> Any:
    """The model.zip to train on: an SB3 one with nothing unpickled from it (its schedules
    rebuilt from the run's ``config.yml``: :func:`~ucpr_gym.training.sb3.model_zip.load_model`),
    an SBX one only when trusted (:func:`~ucpr_gym.training.sbx.loading.load_sbx_model`)."""
    try:
        saved = read_run_config(model.parent / "config.yml")
    except ConfigError:
        saved = {}
    hyper = saved.get("hyperparams") if isinstance(saved.get("hyperparams"), dict) else None
    spaces = (venv.observation_space, venv.action_space)
    try:
        if framework == "sbx":
            return load_sbx_model(cls, model, venv, device="auto")
        return load_model(cls, model, venv, spaces, hyper, training=True, device="auto")
    except CliError as err:
        raise CliError(f"--resume: cannot load as {algo}: {err}") from None
    except Exception as err:  # a damaged or foreign zip: whatever SB3 raised
        if "spaces" in str(err).lower() or isinstance(err, AssertionError) and "shape" in str(err):
            raise CliError(
                f"--resume: {model} was trained on other observation/action spaces than "
                f"{env_id} with these env kwargs (a run of another env?)"
            ) from None
        raise CliError(f"--resume: cannot load {model} as {algo} ({error_reason(err)})") from None


def _new_model(cls: type, algo: str, config: Path, policy: Any, venv: Any, **kwargs) -> Any:
    try:
        return cls(policy, venv, **kwargs)
    except CliError:
        raise
    except Exception as err:  # hyperparameters the algorithm refuses
        raise CliError(f"{config}: cannot build {algo} ({error_reason(err)})") from None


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
    callbacks: Sequence[Any] = (),
    save_freq: int | None = None,
    framework: str | None = None,
) -> Path:
    """Train and save one run; returns its folder. Bad input raises CliError/ValueError.

    The run is built in a hidden folder and published as ``<log_folder>/<algo>/<env>_<k>``
    only once every file of it is written (:mod:`ucpr_gym.training.run_folders`): a failure or
    an interrupt, before or during training or while saving, leaves no run folder (the
    checkpoints of the hidden one go with it), and an error about one of its files names the
    file under the run folder it was written for.

    ``config.yml`` records ``n_timesteps`` (asked) and ``n_timesteps_trained`` (taken: PPO
    collects whole rollouts of ``n_steps × n_envs``, off-policy algorithms steps of ``n_envs``)
    and ``wall_time_s``, the wall-clock seconds of ``learn`` (training, incl. its evaluations
    and checkpoints; not the set-up before it).

    ``vec_env=None`` picks ``native`` (the batched backend) where the env id has one, else
    ``dummy``; the evaluation env is then batched too (one env). ``residual_on`` works with
    every vec env (on ``native`` the scripted controller acts on the whole batch).

    ``save_freq``: env steps between checkpoints (default: the config's ``save_freq``, else
    :data:`~ucpr_gym.training.sb3.factory.DEFAULT_SAVE_FREQ`). The evaluation callback also
    logs the task metrics (:mod:`ucpr_gym.training.task_metrics`).

    ``callbacks`` (SB3 callbacks) run after the checkpoint and evaluation callbacks; one that
    returns False stops training early (the model is still saved), as ``ucpr tune``'s pruning.

    ``framework``: ``sb3`` or ``sbx`` (SBX's algorithms on the same vector envs, callbacks and
    run folder); ``None`` takes the config's ``framework:``, else sb3. ``config.yml`` records it.
    An SBX run also writes the actor file of its final model when its actor is one the file
    expresses (:func:`~ucpr_gym.training.sbx.numpy_actor.save_sbx_actor`); its checkpoints
    are model.zips only.

    ``asymmetric_critic: true`` (PPO on UCPR-v0's batched backend): the value function also
    reads the episode's draw (:mod:`~ucpr_gym.training.options.privileged_vec`), the actor only
    the observation; the run writes the deployable actor file, which evaluation runs.
    ``randomization_curriculum: F`` (``--vec-env native``) widens the training envs'
    randomisation from the nominal robot to the env's own over the first F of the run
    (:mod:`~ucpr_gym.training.options.curriculum`).
    """
    check_env_id(env_id)
    require_extra(("stable_baselines3", "torch"))
    torch.set_num_threads(1)  # small MLPs: threads only contend with the simulator processes
    check_algo(algo)
    config = default_config_path(algo, env_id) if config is None else Path(config)
    raw, hyper = load_hyperparams(config, algo, env_id, framework)
    framework = framework_of(raw, f"{config}: {env_id}", framework)
    cls = algo_class(algo, framework)
    kwargs = {**hyper.pop("env_kwargs", {}), **(env_kwargs or {})}
    residual_on = hyper.pop("residual_on", None)
    frame_stack = int(hyper.pop("frame_stack", None) or 1)
    asymmetric = hyper.pop("asymmetric_critic", False)
    curriculum = hyper.pop("randomization_curriculum", None)
    with_history_frames(hyper, frame_stack, str(config))
    total = int(n_timesteps if n_timesteps is not None else hyper.pop("n_timesteps"))
    hyper.pop("n_timesteps", None)
    config_freq = hyper.pop("save_freq", None)
    every = (
        check_save_freq(save_freq, "--save-freq")
        if save_freq is not None
        else config_freq or DEFAULT_SAVE_FREQ
    )
    n_envs = int(n_envs if n_envs is not None else hyper.pop("n_envs", 1))
    hyper.pop("n_envs", None)
    check_seed(seed, n_envs)
    check_env_starts(env_id, kwargs, residual_on, seed)  # bad kwargs fail before any folder
    normalize = hyper.pop("normalize", False)
    norm_kwargs = normalize if isinstance(normalize, dict) else {}
    policy = hyper.pop("policy", "MlpPolicy")
    noise_type, noise_std = hyper.pop("noise_type", None), hyper.pop("noise_std", 0.1)
    vec_env = default_vec_env(env_id, residual_on) if vec_env is None else vec_env
    check_n_envs(env_id, n_envs, vec_env)
    asymmetric = check_asymmetric(asymmetric, algo, env_id, vec_env, policy, str(config))
    curriculum = check_curriculum(curriculum, vec_env, str(config))
    resume_model, resume_norm = (
        _resolve_resume(
            resume, algo, bool(normalize), residual_on, frame_stack, framework, asymmetric
        )
        if resume is not None
        else (None, None)
    )
    if vec_env == NATIVE:  # fails before any folder exists
        make_native_vec_env(env_id, 1, None, kwargs, residual_on=residual_on).close()

    # Everything is built in a hidden folder, published as <env>_<k> once all of it is written.
    staged = StagedRunDir(Path(log_folder) / algo, env_id)
    run = staged.path
    venv = eval_env = None
    try:
        venv = make_vec(env_id, kwargs, n_envs, seed, vec_env, run / "monitor", residual_on)
        eval_vec = NATIVE if vec_env == NATIVE else "dummy"
        eval_env = make_vec(env_id, kwargs, 1, seed + EVAL_SEED_OFFSET, eval_vec, None, residual_on)
        venv, eval_env = stack_vec_env(venv, frame_stack), stack_vec_env(eval_env, frame_stack)
        if asymmetric:  # the draw appended for the critic (after the stack, before the norm)
            venv, eval_env = PrivilegedObservation(venv), PrivilegedObservation(eval_env)
            policy = AsymmetricActorCriticPolicy
            hyper["policy_kwargs"] = {
                **(hyper.get("policy_kwargs") or {}),
                "actor_inputs": venv.observation_size,
            }
        if normalize:
            if resume_norm is not None:
                venv = vec_normalize(venv, resume_norm)
            else:
                venv = VecNormalize(venv, **{"norm_obs": True, "norm_reward": True, **norm_kwargs})
            eval_env = VecNormalize(
                eval_env,
                training=False,
                norm_reward=False,
                **{k: v for k, v in norm_kwargs.items() if k not in ("norm_reward",)},
            )
        if noise_type is not None:
            if noise_type != "normal":
                raise CliError(f"{config}: noise_type {noise_type!r} not supported (use 'normal')")
            dim = venv.action_space.shape[0]
            hyper["action_noise"] = NormalActionNoise(np.zeros(dim), noise_std * np.ones(dim))
        if resume_model is not None:
            model = _load_model(cls, algo, env_id, resume_model, venv, framework)
            if model.observation_space != venv.observation_space:
                raise CliError(f"--resume: model {resume_model} was trained on other spaces")
        else:
            model = _new_model(cls, algo, config, policy, venv, seed=seed, verbose=verbose, **hyper)
        model.tensorboard_log = str(run / "tb")
        all_callbacks = [
            CheckpointCallback(
                save_freq=max(every // n_envs, 1),
                save_path=str(run / "checkpoints"),
                name_prefix="model",
                save_vecnormalize=bool(normalize),
            )
        ]
        if curriculum is not None:  # sets the training envs' ranges before learn() resets them
            all_callbacks.append(RandomizationCurriculum(venv, curriculum, total))
        if eval_freq > 0:
            all_callbacks.append(
                TaskMetricsEvalCallback(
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
            "framework": framework,
            "config": str(config),
            "seed": seed,
            "n_timesteps": total,
            "n_envs": n_envs,
            "vec_env": vec_env,
            "env_kwargs": kwargs,
            "residual_on": residual_on,
            "frame_stack": frame_stack,
            "asymmetric_critic": asymmetric,
            "randomization_curriculum": curriculum,
            "eval_freq": eval_freq,
            "eval_episodes": eval_episodes,
            "save_freq": every,
            "resumed_from": None if resume_model is None else str(resume_model),
            "hyperparams": raw,
        }
        (run / "config.yml").write_text(dump_yaml(resolved))
        text = command or "ucpr_gym.training.sb3.train.train(...)"
        (run / "command.txt").write_text(text + "\n")
        start = model.num_timesteps if resume_model is not None else 0
        t0 = time.perf_counter()
        model.learn(
            total_timesteps=total,
            callback=[
                *all_callbacks,
                *callbacks,
                *([StderrProgressBar(algo)] if progress_bar else []),
            ],
            progress_bar=False,  # SB3's bar writes to stdout: StderrProgressBar instead
            reset_num_timesteps=resume_model is None,
            tb_log_name=algo,
        )
        with naming_file(run / "model.zip"):
            model.save(str(run / "model.zip"))
        if normalize:
            save_normalization(venv, run)
        if framework == "sbx":  # the actor file: evaluated with nothing unpickled
            from ucpr_gym.training.sbx.numpy_actor import save_sbx_actor  # optional: sbx

            save_sbx_actor(run, model, stats_of(venv) if normalize else None)
        if asymmetric:  # the deployable actor: the env's observation only
            save_asymmetric_actor(run, model, stats_of(venv) if normalize else None)
        resolved["n_timesteps_trained"] = int(model.num_timesteps - start)
        resolved["wall_time_s"] = round(time.perf_counter() - t0, 3)
        (run / "config.yml").write_text(dump_yaml(resolved))
        _close(venv, eval_env)  # the Monitor files flushed before the folder is
        venv = eval_env = None
        return staged.publish()
    except BaseException as exc:
        try:
            _close(venv, eval_env)
        finally:
            staged.discard_after(exc)
        raise


def _close(*vec_envs: Any) -> None:
    for v in vec_envs:
        if v is not None:
            v.close()
