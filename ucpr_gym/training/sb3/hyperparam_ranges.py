"""The valid range of each numeric SB3 hyperparameter the training configs and the tune spaces
set, so that a value SB3 would fail on (or silently misuse) is refused when the file is read,
before any run folder or study exists.

A config's value is checked by :func:`check_hyperparam` (``ucpr train``, ``ucpr imitate`` and
every trial read configs through :func:`~ucpr_gym.training.sb3.factory.load_hyperparams`); a
tune space's parameter by :func:`check_param_range`, on both bounds of a ``float``/``int``
distribution (the ranges are intervals, so every value between them is valid too) and on every
categorical choice. ``policy_kwargs.net_arch`` is checked by its own rule (:func:`net_arch_problem`:
positive integer widths up to :data:`MAX_LAYER_WIDTH`, before any network is built). Names not
listed here (``policy_kwargs``, ``env_kwargs``, ``normalize``, ...) are checked where they are
used.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from ucpr_gym.config_io import ConfigError, short_repr

__all__ = [
    "HYPERPARAM_RANGES",
    "MAX_LAYERS",
    "MAX_LAYER_WIDTH",
    "NET_ARCH_NETWORKS",
    "Range",
    "check_hyperparam",
    "check_param_range",
    "net_arch_problem",
]


@dataclass(frozen=True)
class Range:
    """An interval of valid values (``low``/``high`` excluded where ``*_open``); ``integer``:
    only integers; ``also``: values valid outside the interval (e.g. SB3's ``-1``)."""

    low: float = -math.inf
    high: float = math.inf
    low_open: bool = False
    high_open: bool = False
    integer: bool = False
    also: tuple[float, ...] = ()

    def contains(self, value: float) -> bool:
        if value in self.also:
            return True
        if self.integer and value != int(value):
            return False
        above = value > self.low if self.low_open else value >= self.low
        below = value < self.high if self.high_open else value <= self.high
        return above and below

    def describe(self) -> str:
        kind = "an integer" if self.integer else "a number"
        parts = []
        if self.low > -math.inf:
            parts.append(f"{'>' if self.low_open else '>='} {self.low:g}")
        if self.high < math.inf:
            parts.append(f"{'<' if self.high_open else '<='} {self.high:g}")
        text = f"{kind} {' and '.join(parts)}" if parts else kind
        return text + "".join(f" (or {a:g})" for a in self.also)


#: The widest hidden layer ``policy_kwargs.net_arch`` (and RecurrentPPO's LSTM state,
#: ``lstm_hidden_size``) may ask for: 16 times the widest shipped config's (256). Two such layers
#: are 16.8 M weights (67 MB in float32); a width of 10**9 would allocate gigabytes before the
#: first step.
MAX_LAYER_WIDTH = 4096
#: The most hidden layers one network of ``net_arch`` (or stacked LSTM layers) may have.
MAX_LAYERS = 64

_POSITIVE = Range(0.0, low_open=True)
_NON_NEGATIVE = Range(0.0)
_UNIT = Range(0.0, 1.0)
_COUNT = Range(1.0, integer=True)

#: Algorithm argument (or ``n_envs``, or ``policy_kwargs.<arg>``) -> its valid values, for
#: PPO, SAC, TD3, TQC and RecurrentPPO.
HYPERPARAM_RANGES: dict[str, Range] = {
    "n_envs": _COUNT,
    "learning_rate": _POSITIVE,
    "n_steps": _COUNT,
    # PPO's advantage normalisation needs 2; a minibatch of 1 is no use to the others either
    "batch_size": Range(2.0, integer=True),
    "n_epochs": _COUNT,
    "gamma": _UNIT,
    "gae_lambda": _UNIT,
    "clip_range": _POSITIVE,
    "clip_range_vf": _POSITIVE,
    "ent_coef": _NON_NEGATIVE,
    "vf_coef": _NON_NEGATIVE,
    "max_grad_norm": _POSITIVE,
    "target_kl": _POSITIVE,
    "buffer_size": _COUNT,
    "learning_starts": Range(0.0, integer=True),
    "tau": Range(0.0, 1.0, low_open=True),
    "train_freq": _COUNT,
    "gradient_steps": Range(1.0, integer=True, also=(-1.0,)),  # -1: as many as env steps
    "target_update_interval": _COUNT,
    "policy_delay": _COUNT,
    "target_policy_noise": _NON_NEGATIVE,
    "target_noise_clip": _NON_NEGATIVE,
    "top_quantiles_to_drop_per_net": Range(0.0, integer=True),
    # RecurrentPPO's LSTM (policy_kwargs of MlpLstmPolicy)
    "policy_kwargs.lstm_hidden_size": Range(1.0, MAX_LAYER_WIDTH, integer=True),
    "policy_kwargs.n_lstm_layers": Range(1.0, MAX_LAYERS, integer=True),
}


#: The networks the mapping form of ``net_arch`` may name: SB3's actor (``pi``), the value
#: function of the on-policy algorithms (``vf``) and the Q-networks of the off-policy ones (``qf``).
NET_ARCH_NETWORKS = ("pi", "vf", "qf")


def _layers_problem(layers: Any) -> str | None:
    if not isinstance(layers, list | tuple):
        return f"must be a list of layer widths, got {short_repr(layers, 40)}"
    if len(layers) > MAX_LAYERS:
        return f"has {len(layers)} layers, at most {MAX_LAYERS} allowed"
    for width in layers:
        if isinstance(width, bool) or not isinstance(width, int):
            where = short_repr(layers, 60)
            return f"layer width {short_repr(width, 30)} is not an integer (in {where})"
        if not 1 <= width <= MAX_LAYER_WIDTH:
            return (
                f"layer width {width} is not in 1..{MAX_LAYER_WIDTH} (in {short_repr(layers, 60)})"
            )
    return None


def net_arch_problem(value: Any) -> str | None:
    """Why ``value`` is no valid ``policy_kwargs.net_arch`` (None if it is).

    Valid: a list of hidden-layer widths, each an integer from 1 to :data:`MAX_LAYER_WIDTH`,
    at most :data:`MAX_LAYERS` of them (``[]``: no hidden layer, a linear policy, as the shipped
    ``UCPR-v0`` agent's); or SB3's mapping form ``{pi: [...], vf: [...]}`` (``qf`` for the
    off-policy critics), a non-empty mapping of :data:`NET_ARCH_NETWORKS` to such lists. An
    unknown network name is refused (SB3 would ignore it silently)."""
    if isinstance(value, dict):
        if not value:
            return f"must name its networks ({', '.join(NET_ARCH_NETWORKS)}), got {{}}"
        for key, layers in value.items():
            if key not in NET_ARCH_NETWORKS:
                return (
                    f"names network {short_repr(key, 30)}, not one of "
                    f"{', '.join(NET_ARCH_NETWORKS)}"
                )
            problem = _layers_problem(layers)
            if problem:
                return f"{key} {problem}"
        return None
    return _layers_problem(value)


def _problem(name: str, value: Any) -> str | None:
    """Why ``value`` is not a valid ``name`` (None if it is, or if it is not a plain number:
    ``ent_coef: auto``, a ``lin_`` schedule, ``train_freq: [1, episode]`` are checked by SB3's
    own parsing and the config reader)."""
    if name == "policy_kwargs.net_arch":
        return net_arch_problem(value)
    valid = HYPERPARAM_RANGES.get(name)
    if valid is None or value is None or isinstance(value, str | list | tuple | dict):
        return None
    if isinstance(value, bool) or not isinstance(value, int | float):
        return f"must be {valid.describe()}, got {short_repr(value, 40)}"
    if valid.integer and not isinstance(value, int) and value not in valid.also:
        return f"must be {valid.describe()}, got {value!r}"
    if not math.isfinite(value) or not valid.contains(value):
        return f"must be {valid.describe()}, got {value!r}"
    return None


def check_hyperparam(name: str, value: Any, where: str) -> None:
    """Raise ConfigError ``"<where>.<name> must be …, got …"`` unless ``value`` is valid."""
    problem = _problem(name, value)
    if problem:
        raise ConfigError(f"{where}.{name} {problem}")


def check_param_range(name: str, values: list[Any], where: str) -> None:
    """Raise ConfigError naming ``where`` unless every one of ``values`` (a distribution's
    bounds, or its choices) is a valid ``name``."""
    for value in values:
        problem = _problem(name, value)
        if problem:
            raise ConfigError(f"{where}: {name} {problem}")
