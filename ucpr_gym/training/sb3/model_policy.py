"""A saved policy (run folder, model.zip, actor file or ``pretrained:<name>``, with its
normalisation statistics) behind the scripted baselines' policy interface, for ``ucpr evaluate``.

Nothing is unpickled: a folder with an actor file (``actor.json`` + ``actor.npz``,
:mod:`~ucpr_gym.training.sb3.numpy_actor`; every shipped agent) is run in numpy without SB3;
a ``model.zip`` is loaded by :func:`~ucpr_gym.training.sb3.model_zip.load_model`."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from ucpr_gym.config_io import ConfigError
from ucpr_gym.errors import CliError
from ucpr_gym.evaluation.pretrained import (
    is_pretrained,
    read_run_config,
    resolve_model_path,
    run_files,
)
from ucpr_gym.training.sb3.action_grid import ActionGrid, action_grid_of
from ucpr_gym.training.sb3.environments import make_controller
from ucpr_gym.training.sb3.factory import FRAMEWORK_ALGOS, algo_class, framework_of
from ucpr_gym.training.sb3.frame_stack import ObservationHistory, frame_stack_of
from ucpr_gym.training.sb3.model_zip import load_model
from ucpr_gym.training.sb3.normalization import observation_normalization, read_normalization
from ucpr_gym.training.sb3.numpy_actor import (
    ACTOR_JSON,
    NumpyActor,
    ObservationNormalization,
    has_actor,
    load_actor,
    numpy_actor,
)
from ucpr_gym.training.sbx.loading import load_sbx_model

__all__ = ["SB3Policy", "load_model_policy"]


class SB3Policy:
    """A saved SB3 model (with its VecNormalize statistics) behind the baseline interface.

    ``base``: the scripted controller the model was trained as a residual on (its action is
    added, as in :class:`ucpr_gym.envs.wrappers.ResidualOnController`). ``history``: the
    observation history of a model trained with ``frame_stack``
    (:class:`~ucpr_gym.training.sb3.frame_stack.ObservationHistory`); the base controller sees
    the env's own observation. An MLP actor-critic's (or SAC/TQC MLP actor's) deterministic
    action is computed in numpy (:mod:`~ucpr_gym.training.sb3.numpy_actor`: the same function,
    a tenth of the time of SB3's ``predict`` inside an evaluation loop); any other model runs
    through ``predict``.
    ``action_grid``: the grid the action is snapped to (:mod:`~ucpr_gym.training.sb3.action_grid`;
    a clone trained with ``ucpr imitate --action-grid expert``). ``actor``: the numpy actor to
    run (an actor file's, then ``model`` may be ``None``; or an SBX model's,
    :mod:`ucpr_gym.training.sbx.numpy_actor`) instead of the one
    :func:`~ucpr_gym.training.sb3.numpy_actor.numpy_actor` finds.

    A model run through ``predict`` gets back the state it returned at the previous step and
    ``episode_start`` True at the first step after :meth:`reset` (each episode of the
    evaluation loop starts with one), as SB3's ``evaluate_policy`` passes them: a recurrent
    policy (RecurrentPPO's LSTM) carries its hidden state through an episode and starts every
    episode from zeros; a feed-forward one ignores both.
    """

    def __init__(
        self,
        name: str,
        model: Any,
        normalization: ObservationNormalization | None = None,
        base: Any = None,
        history: ObservationHistory | None = None,
        action_grid: ActionGrid | None = None,
        actor: NumpyActor | None = None,
    ):
        self.name, self.model, self.base, self.history = name, model, base, history
        self.action_grid = action_grid
        self.normalization = normalization
        policy = getattr(model, "policy", None)
        if actor is None and policy is not None:
            actor = numpy_actor(policy, model.action_space)
        if actor is None and model is None:
            raise ValueError("SB3Policy needs a model or an actor")
        self.actor = actor
        self._state: Any = None
        self._episode_start = np.ones((1,), dtype=bool)

    def reset(self) -> None:
        """A new episode: a base controller, an observation history and a recurrent model's
        state restart (MLPs are stateless)."""
        self._state = None
        self._episode_start = np.ones((1,), dtype=bool)
        if self.base is not None:
            self.base.reset()
        if self.history is not None:
            self.history.reset()

    def normalize(self, obs: np.ndarray) -> np.ndarray:
        return obs if self.normalization is None else self.normalization(obs)

    def act(self, obs: np.ndarray, info: dict[str, Any]) -> np.ndarray:
        seen = obs if self.history is None else self.history(obs)
        z = self.normalize(seen)
        if self.actor is not None:
            action = self.actor(z)
        else:
            action, self._state = self.model.predict(
                z, state=self._state, episode_start=self._episode_start, deterministic=True
            )
            self._episode_start = np.zeros((1,), dtype=bool)
        if self.base is not None:
            action = np.clip(self.base.act(obs, info) + action, -1.0, 1.0)
        if self.action_grid is not None:
            return self.action_grid.snap(action)
        return np.asarray(action, dtype=np.float32)


def load_model_policy(
    path: Path, env: Any, name: str | None = None, trusted: bool = False
) -> tuple[SB3Policy, dict]:
    """Load a run folder, model.zip, actor-file folder or ``pretrained:<name>``; checks its
    spaces against ``env``. Nothing from the files is unpickled (module docstring), except an
    SBX model.zip, which keeps its weights in a pickle: loaded only when ``trusted`` or the
    user sets ``UCPR_TRUST_MODEL_PICKLES=1`` (:mod:`ucpr_gym.training.sbx.loading`). An SBX
    run folder with the actor file ``ucpr train`` wrote (PPO, SAC, TQC) runs from that file."""
    folder = resolve_model_path(path)
    if folder.is_dir() and has_actor(folder):
        try:
            cfg = read_run_config(folder / "config.yml")
        except ConfigError as err:
            raise CliError(f"--model: not a run's config.yml: {err}") from None
        exported = load_actor(folder)
        model, model_file, actor = None, folder / ACTOR_JSON, exported.actor
        spaces = (exported.observation_space, exported.action_space)
        norm = exported.normalization
    else:
        model_file, folder, cfg = run_files(path)
        norm = observation_normalization(read_normalization(folder))
        framework = framework_of(cfg, f"--model {folder / 'config.yml'}")
        model, actor = _load_zip(model_file, cfg, env, framework, trusted), None
        if framework == "sbx":
            from ucpr_gym.training.sbx.numpy_actor import sbx_numpy_actor  # optional: sbx

            actor = sbx_numpy_actor(model.policy, model.action_space)
        spaces = (model.observation_space, model.action_space)
    base = env.unwrapped
    try:
        n_stack = frame_stack_of(cfg, f"--model {folder / 'config.yml'}")
        grid = action_grid_of(cfg, base.action_space.shape[0], f"--model {folder / 'config.yml'}")
    except ConfigError as err:
        raise CliError(str(err)) from None
    history = ObservationHistory(base.observation_space, n_stack) if n_stack > 1 else None
    obs_space = base.observation_space if history is None else history.observation_space
    if spaces[0] != obs_space or spaces[1] != base.action_space:
        stacked = f" ({n_stack} frames stacked)" if history is not None else ""
        raise CliError(
            f"--model {model_file}: trained on spaces {spaces[0]} / "
            f"{spaces[1]}, but the env has {obs_space}{stacked} / "
            f"{base.action_space}"
        )
    if norm is not None and norm.mean.shape != obs_space.shape:
        raise CliError(
            f"--model {model_file}: its normalisation statistics are for observations of "
            f"shape {norm.mean.shape}, the env's are {obs_space.shape}"
        )
    base_name = cfg.get("residual_on")
    base = make_controller(base_name, env) if base_name else None
    algo_label = (
        "bc" if str(cfg.get("method", "")).startswith("bc") else cfg.get("algo", "model")
    ) + (f"+{base_name}" if base_name else "")
    stem = "" if Path(model_file).name in ("model.zip", ACTOR_JSON) else f"/{Path(model_file).stem}"
    label = name or (
        str(path) if is_pretrained(path) else f"{algo_label}:{Path(model_file).parent.name}{stem}"
    )
    policy = SB3Policy(
        label, model, norm, base=base, history=history, action_grid=grid, actor=actor
    )
    return policy, cfg


def _load_zip(
    model_file: Path, cfg: dict[str, Any], env: Any, framework: str, trusted: bool = False
) -> Any:
    """The model.zip as the first of the run's algorithm (else any of the framework's) that
    loads it: an SB3 zip with its spaces rebuilt against the env's (nothing unpickled), an SBX
    zip only when trusted (:func:`~ucpr_gym.training.sbx.loading.load_sbx_model`)."""
    known = FRAMEWORK_ALGOS[framework]
    algos = [cfg["algo"]] if cfg.get("algo") in known else list(known)
    algo_class(algos[0], framework)  # a framework or extra not installed: its one-line error
    hyper = cfg.get("hyperparams") if isinstance(cfg.get("hyperparams"), dict) else None
    try:
        n_stack = frame_stack_of(cfg, f"--model {model_file.parent / 'config.yml'}")
    except ConfigError as err:
        raise CliError(str(err)) from None
    base = env.unwrapped
    obs_space = (
        base.observation_space
        if n_stack == 1
        else ObservationHistory(base.observation_space, n_stack).observation_space
    )
    refusals = []
    for algo in algos:
        try:
            if framework == "sbx":
                return load_sbx_model(algo_class(algo, framework), model_file, trusted=trusted)
            spaces = (obs_space, base.action_space)
            return load_model(algo_class(algo), model_file, None, spaces, hyper)
        except CliError as err:  # refused before SB3 saw it
            refusals.append(err)
        except Exception:  # not a model of this algorithm (or not a model at all)
            continue
    if len(refusals) == len(algos):
        raise refusals[0]
    raise CliError(f"--model: {model_file} is not a model of {', '.join(algos)}")
