"""The search space of ``ucpr tune``: a YAML file (``configs/tune/<algo>_<task>.yaml``) read and
checked strictly, sampled into an ``agents.train`` config per trial.

A space file has these keys (only ``params`` is required)::

    base: ../agents/ppo_ucpr.yaml   # the agents.train config the sampled values override
    objective: rms_error_m          # what the study optimises (see OBJECTIVES)
    validation: {seed: 5000, episodes: 5, evaluations: 4}
    params:                         # dotted paths into the base config's section
      learning_rate: {distribution: float, low: 1.0e-5, high: 1.0e-3, log: true}
      n_steps: {distribution: categorical, choices: [128, 256, 512]}
      policy_kwargs.net_arch: {distribution: categorical, choices: [[64, 64], [128, 128]]}
      env_kwargs.reward_weights.tension_smoothness: {distribution: float, low: 0.0, high: 0.2}

``base`` is relative to the space file; its ``framework:`` (sb3 unless it says sbx) is the one the
trials train with. A parameter is an algorithm argument (or ``n_envs``,
``normalize.<arg>``), ``policy_kwargs.<arg>`` of the policy class, ``env_kwargs.<arg>`` of the
env or ``env_kwargs.reward_weights.<term>``; anything else, an unknown distribution or bad bounds
raise :class:`~ucpr_gym.config_io.ConfigError` (one line).
"""

from __future__ import annotations

import copy
import importlib
import inspect
import json
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym
from stable_baselines3.common.vec_env import VecNormalize

from ucpr_gym.config_io import CONFIG_DIR, ConfigError, dump_yaml, load_yaml, short_repr
from ucpr_gym.errors import CliError
from ucpr_gym.seeds import HELD_OUT_SEED
from ucpr_gym.training.sb3.environments import check_env_starts
from ucpr_gym.training.sb3.factory import TASKS, algo_class, framework_of, load_hyperparams
from ucpr_gym.training.sb3.hyperparam_ranges import check_param_range
from ucpr_gym.training.tune.params import Param, parse_param

__all__ = [
    "OBJECTIVES",
    "TEST_SEED",
    "Param",
    "SearchSpace",
    "check_space",
    "default_space_path",
    "load_space",
    "set_path",
]

#: Objective name -> Optuna direction (the metric is the validation mean over episodes).
OBJECTIVES = {
    "rms_error_m": "minimize",
    "tension_ripple_n_s": "minimize",
    "episode_return": "maximize",
    "success": "maximize",
}
#: First held-out evaluation seed of ``ucpr evaluate``: validation seeds must stay below it.
TEST_SEED = HELD_OUT_SEED
_TOP_KEYS = {"base", "objective", "validation", "params"}
_VALIDATION_DEFAULTS = {"seed": 5000, "episodes": 5, "evaluations": 4}
#: Keys of the config section that the tuner owns or that the batched backend cannot use.
_FIXED = {"n_timesteps", "policy", "residual_on", "env_kwargs", "policy_kwargs", "normalize"}


def default_space_path(algo: str, env_id: str) -> Path:
    """``configs/tune/<algo>_<task>.yaml`` (the shipped space of that pair)."""
    return CONFIG_DIR / "tune" / f"{algo}_{TASKS.get(env_id, env_id)}.yaml"


@dataclass(frozen=True)
class SearchSpace:
    """A checked space file: the base config, objective, validation seeds and parameters."""

    path: Path
    env_id: str
    algo: str
    base_path: Path
    base: dict[str, Any]
    objective: str
    validation_seed: int
    validation_episodes: int
    evaluations: int
    params: tuple[Param, ...] = field(default=())

    @property
    def direction(self) -> str:
        return OBJECTIVES[self.objective]

    @property
    def validation_seeds(self) -> list[int]:
        return list(range(self.validation_seed, self.validation_seed + self.validation_episodes))

    def config_section(self, values: dict[str, Any]) -> dict[str, Any]:
        """The base section with the sampled ``values`` (dotted paths) written in."""
        section = copy.deepcopy(self.base)
        for name, value in values.items():
            set_path(section, name, value)
        return section

    def signature(self) -> dict[str, Any]:
        """What makes two studies the same (stored in the study, compared on joining)."""
        return json.loads(
            json.dumps(
                {
                    "env": self.env_id,
                    "algo": self.algo,
                    "objective": self.objective,
                    "direction": self.direction,
                    "base": self.base,
                    "validation": {
                        "seed": self.validation_seed,
                        "episodes": self.validation_episodes,
                        "evaluations": self.evaluations,
                    },
                    "params": {p.name: p.as_dict() for p in self.params},
                },
                default=str,
            )
        )


def set_path(section: dict[str, Any], dotted: str, value: Any) -> None:
    """``section[a][b][c] = value`` for ``dotted = "a.b.c"`` (missing mappings created)."""
    *parents, leaf = dotted.split(".")
    node = section
    for key in parents:
        child = node.get(key)
        if child is None:
            child = node[key] = {}
        elif not isinstance(child, dict):
            raise ConfigError(f"{dotted}: {key} is {child!r} in the base config, not a mapping")
        node = child
    node[leaf] = value


def _accepted(fn: Any) -> set[str]:
    return set(inspect.signature(fn).parameters) - {"self", "args", "kwargs"}


def env_class(env_id: str) -> type:
    module, _, name = str(gym.spec(env_id).entry_point).partition(":")
    return getattr(importlib.import_module(module), name)


def _reward_terms(env_id: str) -> set[str]:
    """The env's reward term names (the default ``reward_weights`` its module passes on)."""
    module = importlib.import_module(env_class(env_id).__module__)
    return set(getattr(module, "REWARD_DEFAULTS", {}))


def _check_name(name: str, cls: type, env_id: str, where: str, policy: str) -> None:
    """Raise unless ``name`` is a parameter the algorithm, its ``policy`` (the base config's
    alias: ``MlpPolicy``, RecurrentPPO's ``MlpLstmPolicy``) or the env takes."""
    parts = name.split(".")
    algo_args = _accepted(cls.__init__) - {"policy", "env"}
    head = parts[0]
    if len(parts) == 1:
        if head in _FIXED or head not in algo_args | {"n_envs"}:
            raise ConfigError(
                f"{where}: unknown parameter {name!r} (not an argument of {cls.__name__}"
                " nor n_envs; n_timesteps is -n)"
            )
        return
    if head == "policy_kwargs" and len(parts) == 2:
        accepted = _accepted(cls.policy_aliases[policy].__init__)
        if parts[1] in accepted - {"observation_space", "action_space"}:
            return
    elif head == "normalize" and len(parts) == 2:
        if parts[1] in _accepted(VecNormalize.__init__) - {"venv", "training"}:
            return
    elif head == "env_kwargs" and parts[1:2] == ["reward_weights"] and len(parts) == 3:
        terms = _reward_terms(env_id)
        if parts[2] in terms:
            return
        raise ConfigError(
            f"{where}: unknown reward weight {parts[2]!r} of {env_id}; valid: {sorted(terms)}"
        )
    elif head == "env_kwargs" and len(parts) == 2:
        if parts[1] in _accepted(env_class(env_id).__init__) - {"render_mode"}:
            return
    raise ConfigError(f"{where}: unknown parameter {name!r} for {cls.__name__} on {env_id}")


def _validation(raw: Any, path: Path) -> dict[str, int]:
    if raw is None:
        raw = {}
    if not isinstance(raw, dict):
        raise ConfigError(f"{path}: validation must be a mapping, got {raw!r:.60}")
    extra = sorted(set(raw) - set(_VALIDATION_DEFAULTS))
    if extra:
        raise ConfigError(f"{path}: validation: unknown key(s) {extra}")
    out = {**_VALIDATION_DEFAULTS, **raw}
    for key, value in out.items():
        if isinstance(value, bool) or not isinstance(value, int) or value < (key != "seed"):
            raise ConfigError(f"{path}: validation.{key} must be an integer >= 1, got {value!r}")
    if out["seed"] + out["episodes"] > TEST_SEED:
        raise ConfigError(
            f"{path}: validation seeds {out['seed']}…{out['seed'] + out['episodes'] - 1} reach "
            f"the held-out evaluation seeds ({TEST_SEED}+)"
        )
    return out


def load_space(path: Path, env_id: str, algo: str) -> SearchSpace:
    """Read and check a space file for ``algo`` on ``env_id`` (nothing is written)."""
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"--space {path} does not exist")
    data = load_yaml(path)
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: expected a mapping with 'params', got {data!r:.60}")
    extra = sorted(set(data) - _TOP_KEYS)
    if extra:
        raise ConfigError(f"{path}: unknown key(s) {extra}; valid: {sorted(_TOP_KEYS)}")
    base = data.get("base")
    if "base" in data and not (isinstance(base, str) and base.strip()):
        raise ConfigError(
            f"{path}: base must be the path of an agents config (a string), got "
            f"{short_repr(base, 40)}"
        )
    base_path = path.parent / base if "base" in data else None
    if base_path is None:
        base_path = CONFIG_DIR / "agents" / f"{algo}_{TASKS.get(env_id, env_id)}.yaml"
    raw, resolved = load_hyperparams(base_path, algo, env_id)
    if raw.get("residual_on") is not None:
        raise ConfigError(f"{base_path}: residual_on cannot run on the batched backend")
    objective = data.get("objective", "rms_error_m")
    if objective not in OBJECTIVES:
        raise ConfigError(
            f"{path}: unknown objective {objective!r}; valid: {', '.join(OBJECTIVES)}"
        )
    val = _validation(data.get("validation"), path)
    params_raw = data.get("params")
    if params_raw is None:
        params_raw = {}
    if not isinstance(params_raw, dict):
        raise ConfigError(f"{path}: params must be a mapping of name -> distribution")
    cls = algo_class(algo, framework_of(raw, f"{base_path}: {env_id}"))
    params = []
    for name, spec in params_raw.items():
        where = f"{path}: params.{name}"
        _check_name(str(name), cls, env_id, where, resolved["policy"])
        param = parse_param(str(name), spec, where)
        bounds = [param.low, param.high]
        if param.distribution == "int":
            bounds = [int(b) for b in bounds]
        check_param_range(param.name, list(param.choices) or bounds, where)
        params.append(param)
    return SearchSpace(
        path,
        env_id,
        algo,
        base_path,
        raw,
        objective,
        val["seed"],
        val["episodes"],
        val["evaluations"],
        tuple(params),
    )


def check_space(space: SearchSpace) -> None:
    """Build the base config with every parameter at its first value (low end / first choice)
    and start its env, so that a space that cannot train fails before anything is written."""
    values = {p.name: p.choices[0] if p.choices else p.low for p in space.params}
    for p in space.params:
        if p.distribution == "int":
            values[p.name] = int(p.low)
    section = space.config_section(values)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / space.base_path.name
        path.write_text(dump_yaml({space.env_id: section}))
        try:
            load_hyperparams(path, space.algo, space.env_id)
        except (CliError, ConfigError) as err:
            raise ConfigError(f"{space.path}: {str(err).replace(str(path) + ': ', '')}") from None
    check_env_starts(space.env_id, section.get("env_kwargs") or {}, None, 0)
