"""One parameter of a ``ucpr tune`` search space: its Optuna distribution, read strictly from
the space file (``float``/``int`` with ``low``, ``high``, optional ``log`` or ``step``;
``categorical`` with ``choices``, which may be lists such as ``net_arch`` values)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from ucpr_gym.config_io import ConfigError, dump_yaml

__all__ = ["DISTRIBUTIONS", "Param", "parse_param"]

DISTRIBUTIONS = {
    "float": {"distribution", "low", "high", "log", "step"},
    "int": {"distribution", "low", "high", "log", "step"},
    "categorical": {"distribution", "choices"},
}


@dataclass(frozen=True)
class Param:
    """One sampled parameter: its dotted path and Optuna distribution arguments."""

    name: str
    distribution: str
    low: float | None = None
    high: float | None = None
    log: bool = False
    step: float | None = None
    choices: tuple[Any, ...] = ()

    def labels(self) -> list[Any]:
        """Categorical choices as Optuna stores them (lists become their YAML text)."""
        return [_label(c) for c in self.choices]

    def suggest(self, trial: Any) -> Any:
        """Sample this parameter in ``trial``; returns the config value."""
        if self.distribution == "float":
            return trial.suggest_float(self.name, self.low, self.high, log=self.log, step=self.step)
        if self.distribution == "int":
            step = 1 if self.step is None else int(self.step)
            return trial.suggest_int(
                self.name, int(self.low), int(self.high), log=self.log, step=step
            )
        label = trial.suggest_categorical(self.name, self.labels())
        return self.value_of(label)

    def value_of(self, stored: Any) -> Any:
        """The config value of a stored Optuna value (categorical labels back to lists)."""
        if self.distribution != "categorical":
            return stored
        return self.choices[self.labels().index(stored)]

    def as_dict(self) -> dict[str, Any]:
        out = {"distribution": self.distribution}
        if self.distribution == "categorical":
            out["choices"] = self.labels()
        else:
            out.update(low=self.low, high=self.high, log=self.log, step=self.step)
        return out


def _label(choice: Any) -> Any:
    if choice is None or isinstance(choice, (bool, int, float, str)):
        return choice
    return dump_yaml(choice, sort_keys=True, default_flow_style=True).strip()


def _number(value: Any, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ConfigError(f"{where} must be a finite number, got {value!r:.60}")
    return float(value)


def parse_param(name: str, spec: Any, where: str) -> Param:
    """One ``params`` entry of a space file, checked (ConfigError naming ``where``)."""
    if not isinstance(spec, dict) or "distribution" not in spec:
        raise ConfigError(f"{where}: expected a mapping with 'distribution', got {spec!r:.60}")
    kind = spec["distribution"]
    if kind not in DISTRIBUTIONS:
        raise ConfigError(
            f"{where}: unknown distribution {kind!r}; valid: {', '.join(DISTRIBUTIONS)}"
        )
    extra = sorted(set(spec) - DISTRIBUTIONS[kind])
    if extra:
        raise ConfigError(f"{where}: unknown key(s) {extra} for a {kind} distribution")
    if kind == "categorical":
        choices = spec.get("choices")
        if not isinstance(choices, list) or not choices:
            raise ConfigError(f"{where}: choices must be a non-empty list, got {choices!r:.60}")
        labels = [_label(c) for c in choices]
        if len(set(map(repr, labels))) != len(labels):
            raise ConfigError(f"{where}: choices repeat a value: {choices!r:.60}")
        return Param(name, kind, choices=tuple(choices))
    for key in ("low", "high"):
        if key not in spec:
            raise ConfigError(f"{where}: a {kind} distribution needs '{key}'")
    low, high = _number(spec["low"], f"{where}.low"), _number(spec["high"], f"{where}.high")
    log = spec.get("log", False)
    if not isinstance(log, bool):
        raise ConfigError(f"{where}.log must be true or false, got {log!r:.60}")
    step = spec.get("step")
    step = None if step is None else _number(step, f"{where}.step")
    if not low < high:
        raise ConfigError(f"{where}: bad bounds: low {low:g} must be < high {high:g}")
    if log and low <= 0:
        raise ConfigError(f"{where}: bad bounds: a log distribution needs low > 0, got {low:g}")
    if log and step is not None:
        raise ConfigError(f"{where}: log and step cannot be combined")
    if step is not None and not 0 < step <= high - low:
        raise ConfigError(f"{where}: step must be in (0, high - low], got {step:g}")
    if kind == "int":
        for key, value in (("low", low), ("high", high), ("step", step)):
            if value is not None and value != int(value):
                raise ConfigError(f"{where}.{key} must be an integer, got {value:g}")
    return Param(name, kind, low, high, log, step)
