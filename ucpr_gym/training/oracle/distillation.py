"""The oracle student's distillation: DAgger rounds of labelled rollouts, the student refitted
on everything collected, one run folder. :mod:`ucpr_gym.training.oracle.student` is its
command line (``ucpr oracle-student``) and describes the method."""

from __future__ import annotations

import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ucpr_gym.baselines.oracle import knowledge_groups
from ucpr_gym.config_io import CONFIG_DIR
from ucpr_gym.errors import CliError
from ucpr_gym.training.oracle.labels import collect_student_data
from ucpr_gym.training.sb3.environments import make_env_fn
from ucpr_gym.training.sb3.factory import (
    load_hyperparams,
    require_extra,
)
from ucpr_gym.training.sb3.frame_stack import stack_vec_env
from ucpr_gym.training.sb3.normalization import fit_obs_statistics
from ucpr_gym.training.sb3.regression import (
    fit_actor,
    fit_linear_actor,
    new_fitted_run,
    write_fitted_run,
)

__all__ = [
    "DEFAULT_CONFIG",
    "ENV_ID",
    "RIDGE",
    "STUDENT_BASES",
    "VALIDATION_EVERY",
    "VALIDATION_SEED",
    "check_seeds",
    "train_student",
]

ENV_ID = "UCPR-v0"
#: Episode seeds stay below the validation seeds (5000-5019) and the held-out ones (10000+).
VALIDATION_SEED = 5000
DEFAULT_CONFIG = CONFIG_DIR / "agents" / "ppo_ucpr_student.yaml"
#: Ridge penalty (per sample) of a linear student's closed-form fit.
RIDGE = 1e-3
#: Every k-th episode is kept out of the fit (the validation MSE of ``imitation.csv``).
VALIDATION_EVERY = 10
#: The scripted controllers a student can be a residual on (``residual_on`` of its config).
STUDENT_BASES = ("cascade", "calibrating_cascade")


def check_seeds(seed: Any, n_total: int) -> None:
    """Episode seeds ``seed … seed + n_total − 1`` must lie in 0…VALIDATION_SEED − 1."""
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed <= VALIDATION_SEED:
        raise CliError(f"--seed must be an integer in 0…{VALIDATION_SEED}, got {seed!r}")
    if seed + n_total > VALIDATION_SEED:
        raise CliError(
            f"episode seeds {seed}…{seed + n_total - 1} must lie below {VALIDATION_SEED} "
            "(validation seeds 5000-5019, held-out 10000+)"
        )


def train_student(
    config: Path = DEFAULT_CONFIG,
    seed: int = 0,
    episodes: int = 60,
    dagger_rounds: int = 3,
    dagger_episodes: int = 30,
    epochs: int = 30,
    log_folder: Path = Path("runs"),
    lr: float = 1e-3,
    command: str | None = None,
    verbose: int = 1,
    ridge: float = RIDGE,
    teacher_forget: Sequence[str] = (),
    progress: bool = False,
) -> Path:
    """Distil the oracle into a residual on the config's cascade (module docstring); the run
    folder. ``teacher_forget``: groups of the oracle's knowledge (:data:`~ucpr_gym.baselines.
    oracle.KNOWLEDGE`) its labels are planned without, e.g. ``("vibration",)``; ``progress``:
    a progress bar over the episodes of each round on stderr."""
    require_extra(("stable_baselines3", "torch"))
    from stable_baselines3.common.vec_env import (
        DummyVecEnv,
        VecNormalize,
    )  # optional: stable_baselines3

    for name, value in (("episodes", episodes), ("dagger-episodes", dagger_episodes)):
        if isinstance(value, bool) or not isinstance(value, int) or value <= 0:
            raise CliError(f"--{name} must be an integer > 0, got {value!r}")
    if isinstance(epochs, bool) or not isinstance(epochs, int) or epochs <= 0:
        raise CliError(f"--epochs must be an integer > 0, got {epochs!r}")
    if isinstance(dagger_rounds, bool) or not isinstance(dagger_rounds, int) or dagger_rounds < 0:
        raise CliError(f"--dagger must be an integer >= 0, got {dagger_rounds!r}")
    if not (lr > 0 and np.isfinite(lr)):
        raise CliError(f"--lr must be a finite number > 0, got {lr}")
    if not (ridge >= 0 and np.isfinite(ridge)):
        raise CliError(f"--ridge must be a finite number >= 0, got {ridge}")
    n_total = episodes + dagger_rounds * dagger_episodes
    check_seeds(seed, n_total)
    try:
        teacher_forget = knowledge_groups(teacher_forget)
    except ValueError as err:
        raise CliError(f"--teacher-forget: {err}") from None
    config = Path(config)
    raw, hyper = load_hyperparams(config, "ppo", ENV_ID)
    base = hyper.pop("residual_on", None)
    if base not in STUDENT_BASES:
        raise CliError(
            f"{config}: the student is a residual on a cascade (residual_on: one of "
            f"{', '.join(STUDENT_BASES)}), got {base!r}"
        )
    if hyper.pop("env_kwargs", None):
        raise CliError(f"{config}: the student is distilled on UCPR-v0's defaults (no env_kwargs)")
    n_stack = int(hyper.pop("frame_stack", None) or 1)
    for key in ("asymmetric_critic", "randomization_curriculum"):
        if hyper.pop(key, None):
            raise CliError(f"{config}: {key} configs cannot be distilled (it shapes RL training)")
    normalize = hyper.pop("normalize", False)
    norm_kwargs = normalize if isinstance(normalize, dict) else {}
    for key in ("n_timesteps", "n_envs"):
        hyper.pop(key, None)
    policy_name = hyper.pop("policy", "MlpPolicy")
    linear = list((hyper.get("policy_kwargs") or {}).get("net_arch", [None])) == []

    env = make_env_fn(ENV_ID, {})
    venv = stack_vec_env(DummyVecEnv([lambda: make_env_fn(ENV_ID, {})]), n_stack)
    staged = None
    try:
        model, staged = new_fitted_run(
            config, policy_name, venv, seed, hyper, Path(log_folder) / "student", ENV_ID
        )
        run = staged.path
        t0 = time.perf_counter()
        next_seed = seed
        x, y, ep, rms = collect_student_data(
            env,
            range(next_seed, next_seed + episodes),
            n_stack,
            base=base,
            forget=teacher_forget,
            shown="round 0" if progress else None,
        )
        next_seed += episodes
        norm = VecNormalize(venv, training=False, **{"norm_obs": True, **norm_kwargs})
        norm.norm_reward = False
        if normalize:
            # No std floor: the shipped student was fitted without one (not measured with it).
            fit_obs_statistics(norm, x)

        def normalized(obs: np.ndarray) -> np.ndarray:
            return norm.normalize_obs(obs).astype(np.float32) if normalize else obs

        def student(seen: np.ndarray) -> np.ndarray:
            return model.predict(normalized(seen), deterministic=True)[0]

        rows = []
        for round_k in range(dagger_rounds + 1):
            if round_k > 0:
                nx, ny, nep, rms = collect_student_data(
                    env,
                    range(next_seed, next_seed + dagger_episodes),
                    n_stack,
                    student,
                    base,
                    teacher_forget,
                    shown=f"round {round_k}" if progress else None,
                )
                next_seed += dagger_episodes
                x, y = np.concatenate([x, nx]), np.concatenate([y, ny])
                ep = np.concatenate([ep, nep + ep.max() + 1])
            val = ep % VALIDATION_EVERY == VALIDATION_EVERY - 1
            z = normalized(x)
            if linear:
                train_mse, val_mse = fit_linear_actor(model.policy, z, y, val, ridge)
            else:
                train_mse, val_mse = fit_actor(
                    model.policy, z[~val], y[~val], epochs, lr=lr, seed=seed + round_k,
                    val_obs=z[val], val_target=y[val],
                )  # fmt: skip
            rows.append(
                {
                    "round": round_k,
                    "driver": base if round_k == 0 else f"{base}+student",
                    "samples": len(x),
                    "train_mse": train_mse,
                    "val_mse": val_mse,
                    "rms_error_mm": float(np.mean(rms)) * 1e3,
                    "wall_s": time.perf_counter() - t0,
                }
            )
            if verbose:
                r = rows[-1]
                print(
                    f"round {round_k} ({r['driver']} drove: RMS error {r['rms_error_mm']:.4f} "
                    f"mm); {r['samples']} samples, train MSE {train_mse:.4g}, validation MSE "
                    f"{val_mse:.4g}, {r['wall_s']:.0f} s"
                )
        resolved = {
            "env": ENV_ID,
            "algo": "ppo",
            "method": "oracle-student dagger",
            "expert": "oracle",
            "teacher_forget": list(teacher_forget),
            "config": str(config),
            "seed": seed,
            "episodes": episodes,
            "dagger_rounds": dagger_rounds,
            "dagger_episodes": dagger_episodes,
            "epochs": epochs,
            "lr": lr,
            "ridge": ridge if linear else None,
            "env_kwargs": {},
            "residual_on": base,
            "frame_stack": n_stack,
            "seeds": [seed, seed + n_total - 1],
            "hyperparams": raw,
        }
        text = command or "ucpr_gym.training.oracle.student.train_student(...)"
        write_fitted_run(
            run, model, norm if normalize else None, rows, resolved, text, staged.started_s
        )
        run = staged.publish()
    except BaseException as exc:
        if staged is not None:
            staged.discard_after(exc)  # an OSError about one of its files: named as the user's
        raise
    finally:
        env.close()
        venv.close()
    return run
