"""One ``ucpr tune`` trial: sample a config from the search space, train it with
:func:`ucpr_gym.training.sb3.run.train` on the batched backend, report validation results
to the pruner while it trains, and store its metrics as the trial's user attributes.

Validation runs the policy deterministically on the space's validation seeds (default
5000–5004) through :func:`ucpr_gym.training.evaluate.policies.evaluate_policies` on the batched
backend. Those seeds are disjoint from the training seeds (``seed … seed+n_envs−1``, below
``validation.seed``) and from the held-out evaluation seeds of ``ucpr evaluate`` (10000+). On
an env with a scenario bank (``UCPR-Masts-v1``) the validation env draws its layouts from the
``validation`` split, whatever split the trial trains on (its config's, default ``train``), so
no trial is chosen on a training or test layout. The validation env uses the base config's
reward weights, so that returns of trials that sampled other weights stay comparable.
"""

from __future__ import annotations

import inspect
import math
import os
import socket
from pathlib import Path
from typing import Any

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback

from ucpr_gym.config_io import dump_yaml, load_yaml
from ucpr_gym.evaluation.loop import EvaluationResult
from ucpr_gym.training.evaluate.masts import BANKED_ENVS, VALIDATION_SPLIT
from ucpr_gym.training.evaluate.policies import BATCHED, evaluate_policies
from ucpr_gym.training.sb3.model_policy import SB3Policy, load_model_policy
from ucpr_gym.training.sb3.native_vec import NATIVE
from ucpr_gym.training.sb3.numpy_actor import ObservationNormalization
from ucpr_gym.training.sb3.run import train
from ucpr_gym.training.tune.space import SearchSpace, env_class

__all__ = ["METRIC_ATTRS", "TrialPruned", "run_trial", "worker_id"]

#: Validation metrics stored as user attributes (means over the validation episodes).
METRIC_ATTRS = ("rms_error_m", "tension_ripple_n_s", "success", "episode_return")


class TrialPruned(Exception):
    """The pruner stopped the trial (its last validation value is the trial's value)."""


def worker_id() -> str:
    """``host:pid`` of this worker (stored with each trial)."""
    return f"{socket.gethostname()}:{os.getpid()}"


class _PruningCallback(BaseCallback):
    """Validate every ``every`` steps below ``total``; report to the trial; stop when pruned."""

    def __init__(self, trial: Any, every: int, total: int, validate: Any):
        super().__init__()
        self.trial, self.every, self.total, self.validate = trial, every, total, validate
        self.next = every
        self.pruned_at: int | None = None
        self.last: tuple[float, EvaluationResult] | None = None

    def _on_step(self) -> bool:
        if self.every <= 0 or self.num_timesteps < self.next or self.num_timesteps >= self.total:
            return True
        while self.next <= self.num_timesteps:
            self.next += self.every
        policy = _live_policy(self.model)
        value, result = self.validate(lambda env: policy)
        self.last = (value, result)
        self.trial.report(value, self.num_timesteps)
        if self.trial.should_prune():
            self.pruned_at = self.num_timesteps
            return False
        return True


def _live_policy(model: Any) -> SB3Policy:
    """The model being trained, with a copy of its current normalisation statistics."""
    norm = model.get_vec_normalize_env()
    if norm is None or not norm.norm_obs:
        return SB3Policy("trial", model)
    stats = ObservationNormalization(
        norm.obs_rms.mean.copy(), norm.obs_rms.var.copy(), norm.clip_obs, norm.epsilon
    )
    return SB3Policy("trial", model, stats)


def _failure_error_m(env_id: str, env_kwargs: dict[str, Any]) -> float:
    """The tracking error at which the env terminates (its ``max_error_m``), else 0."""
    params = inspect.signature(env_class(env_id).__init__).parameters
    default = params["max_error_m"].default if "max_error_m" in params else 0.0
    return float(env_kwargs.get("max_error_m", default))


def objective_value(result: EvaluationResult, objective: str, failure_error_m: float) -> float:
    """The objective of a validation result; for ``rms_error_m`` an episode that terminated
    early (a failure) scores at least the env's termination error, so failing is never cheap."""
    if objective == "rms_error_m":
        values = [
            max(e.rms_error_m, failure_error_m) if e.terminated else e.rms_error_m
            for e in result.episodes
        ]
        return float(np.mean(values))
    return result.mean(objective)


def _attrs(result: EvaluationResult) -> dict[str, float]:
    out = {m: result.mean(m) for m in METRIC_ATTRS}
    out["terminated_episodes"] = int(sum(e.terminated for e in result.episodes))
    return out


def validation_env_kwargs(space: SearchSpace, section: dict[str, Any]) -> dict[str, Any]:
    """The trial's env kwargs with the base config's reward weights and, on a scenario-bank
    env, the validation split."""
    kwargs = dict(section.get("env_kwargs") or {})
    if space.env_id in BANKED_ENVS:
        kwargs["split"] = VALIDATION_SPLIT
    base_weights = (space.base.get("env_kwargs") or {}).get("reward_weights")
    if base_weights is None:
        kwargs.pop("reward_weights", None)
    else:
        kwargs["reward_weights"] = base_weights
    return kwargs


def run_trial(
    trial: Any,
    space: SearchSpace,
    n_timesteps: int,
    trials_dir: Path,
    seeds: list[int] | None = None,
    progress: bool = False,
) -> float:
    """Train and validate one trial; returns its objective value (``progress``: the training's
    step bar on stderr).

    Raises:
        TrialPruned: the pruner stopped it (its metrics so far are stored).
        Exception: whatever training raised, or ValueError for a diverged (non-finite) result.
    """
    if seeds is not None:
        values: dict[str, Any] = {}
        seed = int(trial.suggest_categorical("seed", seeds))
    else:
        values = {p.name: p.suggest(trial) for p in space.params}
        seed = 0
    section = space.config_section(values)
    folder = Path(trials_dir) / f"trial_{trial.number:04d}"
    folder.mkdir(parents=True, exist_ok=True)
    config = folder / "config.yaml"
    config.write_text(dump_yaml({space.env_id: section}))
    val_kwargs = validation_env_kwargs(space, section)
    failure_m = _failure_error_m(space.env_id, val_kwargs)

    def validate(factory: Any) -> tuple[float, EvaluationResult]:
        result = evaluate_policies(
            space.env_id, [factory], space.validation_seeds, val_kwargs, backend=BATCHED
        )[0][0]
        value = objective_value(result, space.objective, failure_m)
        if not math.isfinite(value):
            raise ValueError(f"diverged: validation {space.objective} is {value}")
        return value, result

    every = n_timesteps // space.evaluations if space.evaluations > 1 else 0
    callback = _PruningCallback(trial, every, n_timesteps, validate)
    run = train(
        space.env_id,
        space.algo,
        config,
        n_timesteps,
        seed,
        folder,
        vec_env=NATIVE,
        eval_freq=0,
        progress_bar=progress,
        command=f"ucpr tune: trial {trial.number} of study {trial.study.study_name}",
        callbacks=[callback],
    )
    trained = load_yaml(run / "config.yml").get("n_timesteps_trained")
    _set_attrs(trial, {"run": str(run), "n_timesteps_trained": trained})
    if callback.pruned_at is not None:
        assert callback.last is not None
        _set_attrs(trial, {**_attrs(callback.last[1]), "pruned_at": callback.pruned_at})
        raise TrialPruned(f"pruned at {callback.pruned_at} steps")
    # the saved run folder, loaded as ucpr evaluate loads it (model.zip + vecnormalize.npz);
    # this process wrote it, so an SBX zip (a pickle) is trusted
    value, result = validate(lambda env: load_model_policy(run, env, trusted=True)[0])
    _set_attrs(trial, _attrs(result))
    return value


def _set_attrs(trial: Any, attrs: dict[str, Any]) -> None:
    for key, value in attrs.items():
        trial.set_user_attr(key, value)
