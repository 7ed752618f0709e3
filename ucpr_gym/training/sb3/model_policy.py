"""A saved SB3 model (run folder, model.zip or ``pretrained:<name>``, with its VecNormalize
statistics) behind the scripted baselines' policy interface, for ``ucpr evaluate``."""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np

from ucpr_gym.config_io import ConfigError
from ucpr_gym.errors import CliError
from ucpr_gym.evaluation.pretrained import is_pretrained, run_files
from ucpr_gym.training.sb3.action_grid import ActionGrid, action_grid_of
from ucpr_gym.training.sb3.environments import make_controller
from ucpr_gym.training.sb3.factory import FRAMEWORK_ALGOS, algo_class, framework_of
from ucpr_gym.training.sb3.frame_stack import ObservationHistory, frame_stack_of
from ucpr_gym.training.sb3.normalization import read_normalization
from ucpr_gym.training.sb3.numpy_actor import NumpyActor, numpy_actor

__all__ = ["SB3Policy", "load_model_policy"]


class SB3Policy:
    """A saved SB3 model (with its VecNormalize statistics) behind the baseline interface.

    ``base``: the scripted controller the model was trained as a residual on (its action is
    added, as in :class:`ucpr_gym.envs.wrappers.ResidualOnController`). ``history``: the
    observation history of a model trained with ``frame_stack``
    (:class:`~ucpr_gym.training.sb3.frame_stack.ObservationHistory`); the base controller sees
    the env's own observation. An MLP actor-critic's deterministic action is computed in
    numpy (:mod:`~ucpr_gym.training.sb3.numpy_actor`: the same function, a tenth of the time of
    SB3's ``predict`` inside an evaluation loop); any other model runs through ``predict``.
    ``action_grid``: the grid the action is snapped to (:mod:`~ucpr_gym.training.sb3.action_grid`;
    a clone trained with ``ucpr imitate --action-grid expert``). ``actor``: the numpy actor
    to use instead of the SB3 one :func:`~ucpr_gym.training.sb3.numpy_actor.numpy_actor` finds
    (an SBX model's, :mod:`ucpr_gym.training.sbx.numpy_actor`).
    """

    def __init__(
        self,
        name: str,
        model: Any,
        obs_rms: Any = None,
        clip_obs: float = 10.0,
        epsilon: float = 1e-8,
        base: Any = None,
        history: ObservationHistory | None = None,
        action_grid: ActionGrid | None = None,
        actor: NumpyActor | None = None,
    ):
        self.name, self.model, self.base, self.history = name, model, base, history
        self.action_grid = action_grid
        self._rms, self._clip, self._eps = obs_rms, clip_obs, epsilon
        policy = getattr(model, "policy", None)
        if actor is None and policy is not None:
            actor = numpy_actor(policy, model.action_space)
        self.actor = actor

    def reset(self) -> None:
        """A base controller and an observation history restart (MLPs are stateless)."""
        if self.base is not None:
            self.base.reset()
        if self.history is not None:
            self.history.reset()

    def normalize(self, obs: np.ndarray) -> np.ndarray:
        if self._rms is None:
            return obs
        z = (obs - self._rms.mean) / np.sqrt(self._rms.var + self._eps)
        return np.clip(z, -self._clip, self._clip).astype(np.float32)

    def act(self, obs: np.ndarray, info: dict[str, Any]) -> np.ndarray:
        seen = obs if self.history is None else self.history(obs)
        z = self.normalize(seen)
        if self.actor is not None:
            action = self.actor(z)
        else:
            action, _ = self.model.predict(z, deterministic=True)
        if self.base is not None:
            action = np.clip(self.base.act(obs, info) + action, -1.0, 1.0)
        if self.action_grid is not None:
            return self.action_grid.snap(action)
        return np.asarray(action, dtype=np.float32)


def load_model_policy(path: Path, env: Any, name: str | None = None) -> tuple[SB3Policy, dict]:
    """Load a run folder, model.zip or ``pretrained:<name>``; checks its spaces against ``env``.

    The normalisation statistics are read without running code from the folder (``model.zip``
    itself is loaded by SB3 with pickle: a model from an untrusted source is code). The
    framework is the run's ``config.yml``'s (sb3 when it names none)."""
    model_file, folder, cfg = run_files(path)
    stats = read_normalization(folder)
    framework = framework_of(cfg, f"--model {folder / 'config.yml'}")
    known = FRAMEWORK_ALGOS[framework]
    algos = [cfg["algo"]] if cfg.get("algo") in known else list(known)
    algo_class(algos[0], framework)  # a framework or extra not installed: its one-line error
    model = None
    for algo in algos:
        try:
            model = algo_class(algo, framework).load(str(model_file), device="cpu")
            break
        except Exception:  # not a model of this algorithm (or not a model at all)
            continue
    if model is None:
        raise CliError(f"--model: {model_file} is not a model of {', '.join(algos)}")
    base = env.unwrapped
    try:
        n_stack = frame_stack_of(cfg, f"--model {folder / 'config.yml'}")
        grid = action_grid_of(cfg, base.action_space.shape[0], f"--model {folder / 'config.yml'}")
    except ConfigError as err:
        raise CliError(str(err)) from None
    history = ObservationHistory(base.observation_space, n_stack) if n_stack > 1 else None
    obs_space = base.observation_space if history is None else history.observation_space
    if model.observation_space != obs_space or model.action_space != base.action_space:
        stacked = f" ({n_stack} frames stacked)" if history is not None else ""
        raise CliError(
            f"--model {model_file}: trained on spaces {model.observation_space} / "
            f"{model.action_space}, but the env has {obs_space}{stacked} / "
            f"{base.action_space}"
        )
    rms, clip, eps = None, 10.0, 1e-8
    if stats is not None and stats.norm_obs:
        if stats.obs_mean.shape != obs_space.shape:
            raise CliError(
                f"--model {model_file}: its normalisation statistics are for observations of "
                f"shape {stats.obs_mean.shape}, the env's are {obs_space.shape}"
            )
        rms = SimpleNamespace(mean=stats.obs_mean, var=stats.obs_var)
        clip, eps = stats.clip_obs, stats.epsilon
    base_name = cfg.get("residual_on")
    base = make_controller(base_name, env) if base_name else None
    algo_label = (
        "bc" if str(cfg.get("method", "")).startswith("bc") else cfg.get("algo", "model")
    ) + (f"+{base_name}" if base_name else "")
    stem = "" if Path(model_file).name == "model.zip" else f"/{Path(model_file).stem}"
    label = name or (
        str(path) if is_pretrained(path) else f"{algo_label}:{Path(model_file).parent.name}{stem}"
    )
    actor = None
    if framework == "sbx":
        from ucpr_gym.training.sbx.numpy_actor import sbx_numpy_actor  # optional: sbx

        actor = sbx_numpy_actor(model.policy, model.action_space)
    policy = SB3Policy(
        label, model, rms, clip, eps, base=base, history=history, action_grid=grid, actor=actor
    )
    return policy, cfg
