"""Shared pieces of the training commands: algorithms, hyperparameter YAML, ``--env-kwargs``,
the vec-env class and the check that the ``train`` extra is installed.

The command parsers read their choices here, so this module imports no optional dependency at
module level: SB3 and torch are imported by the functions that need them. The envs training
builds are :mod:`ucpr_gym.training.sb3.environments`'s."""

from __future__ import annotations

import difflib
import importlib
import inspect
from pathlib import Path
from typing import Any

import ucpr_gym
from ucpr_gym.config_io import CONFIG_DIR, ConfigError, load_yaml, parse_yaml, short_repr
from ucpr_gym.errors import CliError
from ucpr_gym.training.sb3.frame_stack import check_frame_stack
from ucpr_gym.training.sb3.hyperparam_ranges import check_hyperparam

__all__ = [
    "ACTIVATIONS",
    "ALGOS",
    "FRAMEWORKS",
    "FRAMEWORK_ALGOS",
    "SBX_EXTRA_HINT",
    "TASKS",
    "TRAIN_EXTRA_HINT",
    "VEC_ENVS",
    "DEFAULT_SAVE_FREQ",
    "algo_class",
    "check_algo",
    "check_env_id",
    "check_save_freq",
    "default_config_path",
    "error_reason",
    "framework_of",
    "load_hyperparams",
    "parse_env_kwargs",
    "require_extra",
    "schedule",
    "vec_env_class",
]

ALGOS = ("ppo", "sac", "td3", "tqc", "crossq", "recurrent_ppo")
#: ``--framework`` choices: Stable-Baselines3 (torch) and SBX (Stable Baselines Jax, same API).
FRAMEWORKS = ("sb3", "sbx")
#: The algorithms of each framework (CrossQ is SBX's only; RecurrentPPO, PPO with an LSTM
#: policy, sb3-contrib's only).
FRAMEWORK_ALGOS = {
    "sb3": ("ppo", "sac", "td3", "tqc", "recurrent_ppo"),
    "sbx": ("ppo", "sac", "tqc", "crossq"),
}
#: The algorithms sb3-contrib provides (not Stable-Baselines3 itself), by class name.
_CONTRIB = {"tqc": "TQC", "recurrent_ppo": "RecurrentPPO"}
#: How to install SBX (CPU jax; SBX runs on SB3, so the ``train`` extra too).
SBX_EXTRA_HINT = "pip install 'jax[cpu]' sbx-rl (or pip install 'ucpr_gym[train,jax]')"
#: ``--vec-env`` choices (see :func:`vec_env_class`).
VEC_ENVS = ("dummy", "subproc")
#: How to install what the training commands import (CPU torch first, or pip pulls CUDA).
TRAIN_EXTRA_HINT = (
    "pip install torch --index-url https://download.pytorch.org/whl/cpu, "
    "then pip install 'ucpr_gym[train]'"
)
TASKS = {"UCPR-v0": "ucpr", "UCPR-Masts-v0": "masts", "UCPR-Masts-v1": "masts_v1"}
_SCHEMA_KEYS = {
    "n_timesteps",
    "policy",
    "n_envs",
    "normalize",
    "env_kwargs",
    "policy_kwargs",
    "noise_type",
    "noise_std",
    "residual_on",
    "frame_stack",
    "asymmetric_critic",
    "randomization_curriculum",
    "save_freq",
    "framework",
}
#: Environment steps between checkpoints unless ``--save-freq`` or the config's ``save_freq``.
DEFAULT_SAVE_FREQ = 50_000
#: ``residual_on`` values: the learned action is added to this scripted controller's.
RESIDUAL_BASES = ("integral", "cascade", "calibrating_cascade")  # "pid": deprecated alias
#: RecurrentPPO's ``policy_kwargs`` switches (booleans): the critic shares the actor's LSTM
#: (``shared_lstm``, then without ``enable_critic_lstm``), has its own, or has none.
_LSTM_SWITCHES = ("shared_lstm", "enable_critic_lstm")
#: ``policy_kwargs.features_extractor_class`` names: the history encoder
#: (:mod:`ucpr_gym.training.options.history_encoder`, with ``frame_stack``).
FEATURES_EXTRACTORS = ("history_conv1d",)
#: ``policy_kwargs.activation_fn`` names → ``torch.nn`` classes (SB3); SBX takes flax.linen's
#: function of the name.
ACTIVATIONS = {
    "tanh": "Tanh",
    "relu": "ReLU",
    "elu": "ELU",
    "leaky_relu": "LeakyReLU",
    "gelu": "GELU",
}


def require_extra(modules: tuple[str, ...], hint: str = TRAIN_EXTRA_HINT) -> None:
    """Raise a one-line CliError naming the first of ``modules`` that cannot be imported."""
    for name in modules:
        try:
            importlib.import_module(name)
        except ImportError:
            raise CliError(f"this command needs {name}, which is not installed: {hint}") from None


def vec_env_class(vec_env: str, n_envs: int) -> type:
    """The SB3 VecEnv class for ``--vec-env`` (one process per env only when it pays)."""
    from stable_baselines3.common.vec_env import (
        DummyVecEnv,
        SubprocVecEnv,
    )  # optional: stable_baselines3

    if vec_env not in VEC_ENVS:
        raise CliError(f"unknown --vec-env {vec_env!r}; valid: {', '.join(VEC_ENVS)}")
    return SubprocVecEnv if vec_env == "subproc" and n_envs > 1 else DummyVecEnv


def framework_of(section: dict[str, Any], where: str, override: str | None = None) -> str:
    """The framework a run trains with: ``override`` (``--framework``), else the config
    section's ``framework:``, else ``sb3``; an unknown name raises a one-line CliError."""
    name = override if override is not None else section.get("framework", "sb3")
    if name not in FRAMEWORKS:
        source = "--framework" if override is not None else f"{where}: framework"
        raise CliError(f"unknown {source} {name!r}; valid: {', '.join(FRAMEWORKS)}")
    return name


def check_algo(algo: str) -> str:
    """``algo`` if some framework has it (see :data:`FRAMEWORK_ALGOS`), else a one-line
    CliError suggesting the closest name (before the framework is known: it may be the
    config's)."""
    if algo not in ALGOS:
        hint = difflib.get_close_matches(algo, ALGOS, n=1)
        raise CliError(
            f"unknown --algo {algo!r}; valid: {', '.join(ALGOS)}"
            + (f" (did you mean {hint[0]!r}?)" if hint else "")
        )
    return algo


def algo_class(algo: str, framework: str = "sb3") -> type:
    """The class of ``algo`` in ``framework``: SB3 (sb3-contrib for TQC and RecurrentPPO) or
    SBX."""
    check_algo(algo)
    framework_of({}, "", framework)
    if algo not in FRAMEWORK_ALGOS[framework]:
        others = [f for f in FRAMEWORKS if algo in FRAMEWORK_ALGOS[f]]
        raise CliError(
            f"--algo {algo} is not in --framework {framework} (its algorithms: "
            f"{', '.join(FRAMEWORK_ALGOS[framework])}; {algo} is in --framework {others[0]})"
        )
    if framework == "sbx":
        require_extra(("jax", "sbx"), SBX_EXTRA_HINT)
        import sbx  # optional: sbx

        return {"ppo": sbx.PPO, "sac": sbx.SAC, "tqc": sbx.TQC, "crossq": sbx.CrossQ}[algo]
    if algo in _CONTRIB:
        try:
            import sb3_contrib  # optional: sb3_contrib
        except ImportError:
            raise CliError(f"--algo {algo} needs sb3-contrib (pip install sb3-contrib)") from None
        return getattr(sb3_contrib, _CONTRIB[algo])
    import stable_baselines3 as sb3  # optional: stable_baselines3

    return getattr(sb3, algo.upper())


def check_env_id(env_id: str) -> str:
    """``env_id`` if registered by ucpr_gym, else a CliError suggesting the closest id."""
    if env_id not in ucpr_gym.ENV_IDS:
        hint = difflib.get_close_matches(env_id, ucpr_gym.ENV_IDS, n=1, cutoff=0.3)
        raise CliError(
            f"unknown --env {env_id!r}; valid: {', '.join(ucpr_gym.ENV_IDS)}"
            + (f" (did you mean {hint[0]!r}?)" if hint else "")
        )
    return env_id


def default_config_path(algo: str, env_id: str) -> Path:
    return CONFIG_DIR / "agents" / f"{algo}_{TASKS[env_id]}.yaml"


def schedule(value: Any, where: str) -> Any:
    """``lin_3e-4`` → a linear schedule from 3e-4 to 0 (rl-zoo3 convention)."""
    if isinstance(value, str) and value.startswith("lin_"):
        try:
            start = float(value[4:])
        except ValueError:
            raise ConfigError(f"{where}: bad schedule {value!r} (expected lin_<number>)") from None
        return lambda progress_remaining: progress_remaining * start
    return value


def _policy_kwargs(raw: Any, where: str, framework: str = "sb3") -> dict[str, Any]:
    if not isinstance(raw, dict):
        raise ConfigError(f"{where}: policy_kwargs must be a mapping, got {raw!r}")
    out = dict(raw)
    for key, value in out.items():
        check_hyperparam(f"policy_kwargs.{key}", value, where)
    for key in _LSTM_SWITCHES:
        if key in out and not isinstance(out[key], bool):
            raise ConfigError(
                f"{where}.policy_kwargs.{key} must be true or false, got {out[key]!r:.40}"
            )
    if out.get("shared_lstm") and out.get("enable_critic_lstm", True):
        raise ConfigError(
            f"{where}: policy_kwargs.shared_lstm: true needs enable_critic_lstm: false (the "
            "critic shares the actor's LSTM, has its own, or has none)"
        )
    if "activation_fn" in out:
        name = out["activation_fn"]
        if name not in ACTIVATIONS:
            raise ConfigError(
                f"{where}: policy_kwargs.activation_fn {name!r} not in {sorted(ACTIVATIONS)}"
            )
        if framework == "sbx":
            import flax.linen as fnn  # optional: flax

            out["activation_fn"] = getattr(fnn, name)
        else:
            import torch.nn as nn  # optional: torch

            out["activation_fn"] = getattr(nn, ACTIVATIONS[name])
    if "features_extractor_class" in out:
        name = out["features_extractor_class"]
        if framework != "sb3" or name not in FEATURES_EXTRACTORS:
            raise ConfigError(
                f"{where}: policy_kwargs.features_extractor_class {short_repr(name, 40)} not in "
                f"{sorted(FEATURES_EXTRACTORS)} (sb3 only)"
            )
        from ucpr_gym.training.options.history_encoder import (  # optional: torch
            HistoryConv1dExtractor,
        )

        out["features_extractor_class"] = HistoryConv1dExtractor
    extractor_kwargs = out.get("features_extractor_kwargs", {})
    if not isinstance(extractor_kwargs, dict) or "n_frames" in extractor_kwargs:
        raise ConfigError(
            f"{where}: policy_kwargs.features_extractor_kwargs must be a mapping without "
            f"n_frames (frame_stack sets it), got {short_repr(extractor_kwargs, 60)}"
        )
    return out


def check_save_freq(value: Any, where: str) -> int:
    """``value`` as a checkpoint interval in env steps (an int > 0); ConfigError naming
    ``where`` (the option or the config section) and the value otherwise."""
    if isinstance(value, bool) or not isinstance(value, int) or value <= 0:
        raise ConfigError(
            f"{where}: save_freq must be an integer > 0 (env steps between checkpoints), "
            f"got {value!r:.60}"
        )
    return value


def load_hyperparams(
    path: Path, algo: str, env_id: str, framework: str | None = None
) -> tuple[dict[str, Any], dict[str, Any]]:
    """Read the ``env_id`` section of an rl-zoo3-style YAML file, checked against ``algo`` of
    the framework :func:`framework_of` names (``framework``, else the section's, else sb3).

    Returns:
        (raw, resolved): the section as written (for ``config.yml``) and the values ready for
        the algorithm (schedules and activation functions resolved; no ``framework`` key).
        Nothing is ``eval``'d; unknown keys (neither schema keys nor arguments of the
        algorithm) are errors.
    """
    if not Path(path).is_file():
        raise CliError(f"config {path} does not exist")
    data = load_yaml(path)
    if not isinstance(data, dict):  # never its contents: the file may be any text file
        raise ConfigError(
            f"{path}: not a hyperparameter file (a mapping of env id -> section; found "
            f"{'nothing' if data is None else 'a ' + type(data).__name__})"
        )
    if env_id not in data:
        keys = short_repr(sorted(map(str, data)), 120)
        raise ConfigError(f"{path}: no section for {env_id!r} (sections: {keys})")
    raw = data[env_id]
    if not isinstance(raw, dict):
        raise ConfigError(f"{path}: {env_id} must be a mapping of hyperparameters")
    where = f"{path}: {env_id}"
    framework = framework_of(raw, where, framework)
    cls = algo_class(algo, framework)
    accepted = set(inspect.signature(cls.__init__).parameters) - {"self", "policy", "env"}
    unknown = sorted(set(raw) - _SCHEMA_KEYS - accepted)
    if unknown:
        raise ConfigError(f"{path}: {env_id}: unknown key(s) {unknown} for {algo}")
    res = {k: schedule(v, f"{where}.{k}") for k, v in raw.items() if k != "framework"}
    policies = list(cls.policy_aliases)  # the first is the MLP one (MlpLstmPolicy: recurrent)
    res.setdefault("policy", policies[0])
    if res["policy"] not in policies:
        raise ConfigError(
            f"{where}.policy {short_repr(res['policy'], 40)} is not a policy of {algo} "
            f"(valid: {', '.join(policies)})"
        )
    if "policy_kwargs" in res:
        res["policy_kwargs"] = _policy_kwargs(res["policy_kwargs"], f"{where}", framework)
    if "env_kwargs" in res and not isinstance(res["env_kwargs"], dict):
        raise ConfigError(f"{where}: env_kwargs must be a mapping")
    base = res.get("residual_on")
    if base is not None and base not in (*RESIDUAL_BASES, "pid"):
        raise ConfigError(f"{where}: residual_on must be one of {RESIDUAL_BASES}, got {base!r}")
    check_frame_stack(res.get("frame_stack"), where)
    if not isinstance(res.get("asymmetric_critic", False), bool):
        raise ConfigError(
            f"{where}: asymmetric_critic must be true or false, got {res['asymmetric_critic']!r}"
        )
    n = res.get("n_timesteps", 0)
    if isinstance(n, bool) or not isinstance(n, (int, float)) or n <= 0:
        raise ConfigError(f"{where}: n_timesteps must be a number > 0, got {n!r}")
    if "save_freq" in res:
        check_save_freq(res["save_freq"], where)
    k = res.get("n_envs", 1)
    if isinstance(k, bool) or not isinstance(k, int) or k < 1:
        raise ConfigError(f"{where}: n_envs must be an integer >= 1, got {k!r}")
    defaults = {name: p.default for name, p in inspect.signature(cls.__init__).parameters.items()}
    for key, value in raw.items():  # numbers where the algorithm's default is a number
        default = defaults.get(key)
        number = isinstance(default, (int, float)) and not isinstance(default, bool)
        if number and isinstance(value, (str, bool)) and not callable(res[key]):
            raise ConfigError(
                f"{where}.{key} must be a number (or lin_<number> for a schedule), "
                f"got {value!r:.60}"
            )
    for key, value in raw.items():  # ranges: a value SB3 would fail on, or misuse, is refused
        if key in res and not callable(res[key]):
            check_hyperparam(key, value, where)
    return raw, res


def parse_env_kwargs(items: list[str] | None) -> dict[str, Any]:
    """``key=value`` pairs, values parsed as YAML (``speed=4``, ``path=random``, ``x=[1, 2]``)."""
    out: dict[str, Any] = {}
    for item in items or []:
        key, sep, value = item.partition("=")
        if not sep or not key:
            raise CliError(f"--env-kwargs expects key=value, got {item!r}")
        try:
            out[key] = parse_yaml(value, f"--env-kwargs {key}")
        except ConfigError as err:
            raise CliError(str(err)) from None
    return out


def error_reason(err: BaseException, limit: int = 200) -> str:
    """One short line saying what ``err`` is (its type when it has no message)."""
    text = " ".join(str(err).split())
    return f"{type(err).__name__}: {text}"[:limit] if text else type(err).__name__
