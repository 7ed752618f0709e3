"""Robot parameters: frozen dataclasses loaded from YAML with strict validation.

A robot file (``configs/robot/paper.yaml``) has the sections ``geometry``, ``mass``, ``mast``,
``cable`` and ``winch``. Every key is required, unknown keys are errors, values are checked for
type and range, and every error names the file, the key and the bad value.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

import numpy as np

from ucpr_gym.config_io import (
    ConfigError,
    check_magnitude,
    config_path,
    load_yaml,
    short_repr,
)

__all__ = [
    "CableParams",
    "ConfigError",
    "MastParams",
    "RobotParams",
    "WinchParams",
    "default_robot",
    "load_robot",
]


@dataclass(frozen=True)
class MastParams:
    """Mast actuators: gear drive on the circular rail (angle) and hydraulic cylinder (height).

    Travel is relative to the nominal state (Δθ_i = 0, ΔH_i = 0).
    """

    angle_travel_rad: tuple[float, float]
    height_travel_m: tuple[float, float]
    angle_rate_max_rad_s: float
    height_rate_max_m_s: float
    torque_max_n_m: float
    force_max_n: float


@dataclass(frozen=True)
class CableParams:
    """Elastic unilateral cable: T = max(0, EA/L0·(L − L0) + c·dL/dt), usable in [T_min, T_max]."""

    stiffness_ea_n: float
    damping_n_s_m: float
    tension_min_n: float
    tension_max_n: float


@dataclass(frozen=True)
class WinchParams:
    """Winch drum: the cable rest length follows its command with these limits and a lag."""

    rate_max_m_s: float
    accel_max_m_s2: float
    lag_s: float


@dataclass(frozen=True)
class RobotParams:
    """The whole robot (paper §2, §5). Angles in rad, lengths in m, masses in kg.

    Attributes:
        base_radius_m: R, radius of the circle the masts stand on.
        mast_angles_rad: θ_i, nominal mast angles about the base centre.
        mast_heights_m: H_i, nominal pulley heights.
        platform_radius_m: r, radius of the attachment circle on the end-effector.
        platform_offset_m: h, height of the attachment points above the centroid P.
        end_effector_mass_kg: m_e.
        mast_mass_kg: m_c (I_θ = m_c R²).
        gravity_m_s2: g.
    """

    base_radius_m: float
    mast_angles_rad: tuple[float, float, float]
    mast_heights_m: tuple[float, float, float]
    platform_radius_m: float
    platform_offset_m: float
    end_effector_mass_kg: float
    mast_mass_kg: float
    gravity_m_s2: float
    mast: MastParams
    cable: CableParams
    winch: WinchParams

    @property
    def mast_inertia_kg_m2(self) -> float:
        """I_θ = m_c R² (paper eq. 11)."""
        return self.mast_mass_kg * self.base_radius_m**2

    def replace(self, **changes: Any) -> RobotParams:
        """A copy with some fields changed, validated like a loaded file."""
        new = dataclasses.replace(self, **changes)
        _validate_robot(new, "<replace>")
        return new


# --- loading ---------------------------------------------------------------------------------

# YAML section -> RobotParams attributes it holds (keys are the attribute names).
_SECTIONS = {
    "geometry": (
        "base_radius_m",
        "mast_angles_rad",
        "mast_heights_m",
        "platform_radius_m",
        "platform_offset_m",
    ),
    "mass": ("end_effector_mass_kg", "mast_mass_kg", "gravity_m_s2"),
}
_KEY = {attr: f"{sec}.{attr}" for sec, attrs in _SECTIONS.items() for attr in attrs}
_NESTED = {"mast": MastParams, "cable": CableParams, "winch": WinchParams}
_VECTOR_LEN = {
    "mast_angles_rad": 3,
    "mast_heights_m": 3,
    "angle_travel_rad": 2,
    "height_travel_m": 2,
}


def _number(value: Any, where: str) -> float:
    """``value`` as a float: a finite real number, 0 or of a magnitude in NUMBER_MAGNITUDE."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ConfigError(f"{where}: expected a number, got {short_repr(value)}")
    try:
        number = float(value)
    except OverflowError:
        raise ConfigError(f"{where}: {short_repr(value)} is too large") from None
    if not math.isfinite(number):
        raise ConfigError(f"{where}: expected a finite number, got {short_repr(value)}")
    return check_magnitude(number, where)


def _convert(key: str, value: Any, where: str) -> float | tuple[float, ...]:
    n = _VECTOR_LEN.get(key)
    if n is None:
        return _number(value, where)
    if not isinstance(value, (list, tuple)) or len(value) != n:
        raise ConfigError(f"{where}: expected a list of {n} numbers, got {short_repr(value)}")
    return tuple(_number(v, f"{where}[{k}]") for k, v in enumerate(value))


def _section(data: Any, name: str, source: str) -> dict[str, Any]:
    if not isinstance(data, dict):
        raise ConfigError(f"{source}: section '{name}' must be a mapping, got {short_repr(data)}")
    return data


def _check_keys(got: dict[str, Any], allowed: list[str], where: str) -> None:
    unknown = sorted(set(got) - set(allowed))
    if unknown:
        raise ConfigError(
            f"{where}: unknown key(s) {short_repr(unknown)}; allowed: {sorted(allowed)}"
        )
    missing = [k for k in allowed if k not in got]
    if missing:
        raise ConfigError(f"{where}: missing key(s) {missing}")


def robot_from_dict(data: Any, source: str = "<dict>") -> RobotParams:
    """Build and validate RobotParams from the YAML structure (see configs/robot/paper.yaml)."""
    data = _section(data, "<top>", source)
    _check_keys(data, [*_SECTIONS, *_NESTED], source)
    kwargs: dict[str, Any] = {}
    for sec, attrs in _SECTIONS.items():
        block = _section(data[sec], sec, source)
        _check_keys(block, list(attrs), f"{source}: {sec}")
        for attr in attrs:
            kwargs[attr] = _convert(attr, block[attr], f"{source}: {sec}.{attr}")
    for sec, cls in _NESTED.items():
        block = _section(data[sec], sec, source)
        names = [f.name for f in fields(cls)]
        _check_keys(block, names, f"{source}: {sec}")
        kwargs[sec] = cls(**{k: _convert(k, block[k], f"{source}: {sec}.{k}") for k in names})
    robot = RobotParams(**kwargs)
    _validate_robot(robot, source)
    return robot


def load_robot(path: str | Path | None = None) -> RobotParams:
    """Load a robot YAML file; ``None`` loads the paper's robot (configs/robot/paper.yaml)."""
    path = config_path("robot/paper.yaml") if path is None else Path(path)
    return robot_from_dict(load_yaml(path), str(path))


def default_robot() -> RobotParams:
    """The paper's robot (cached)."""
    global _DEFAULT
    if _DEFAULT is None:
        _DEFAULT = load_robot()
    return _DEFAULT


_DEFAULT: RobotParams | None = None


# --- validation ------------------------------------------------------------------------------


def _positive(value: float, where: str) -> None:
    if not value > 0:
        raise ConfigError(f"{where}: must be > 0, got {value!r}")


def _check_numbers(p: Any, source: str, prefix: str = "") -> None:
    """Every scalar field (recursively) is a finite number of a supported magnitude.

    Covers dicts and ``replace`` as well as files (the YAML loader checks magnitudes itself).
    """
    for f in fields(p):
        value = getattr(p, f.name)
        where = f"{source}: " + (f"{prefix}.{f.name}" if prefix else _KEY.get(f.name, f.name))
        if dataclasses.is_dataclass(value):
            _check_numbers(value, source, f.name)
        elif isinstance(value, tuple):
            for k, v in enumerate(value):
                _number(v, f"{where}[{k}]")
        else:
            _number(value, where)


def _validate_robot(p: RobotParams, source: str) -> None:
    _check_numbers(p, source)
    for name in ("base_radius_m", "end_effector_mass_kg", "mast_mass_kg", "gravity_m_s2"):
        _positive(getattr(p, name), f"{source}: {_KEY[name]}")
    for k, h in enumerate(p.mast_heights_m):
        _positive(h, f"{source}: geometry.mast_heights_m[{k}]")
    if not 0 <= p.platform_radius_m < p.base_radius_m:
        raise ConfigError(
            f"{source}: geometry.platform_radius_m must be in [0, base_radius_m="
            f"{p.base_radius_m}), "
            f"got {p.platform_radius_m!r}"
        )
    m, c, w = p.mast, p.cable, p.winch
    for name in ("angle_rate_max_rad_s", "height_rate_max_m_s", "torque_max_n_m", "force_max_n"):
        _positive(getattr(m, name), f"{source}: mast.{name}")
    for name, (lo, hi) in (
        ("angle_travel_rad", m.angle_travel_rad),
        ("height_travel_m", m.height_travel_m),
    ):
        if not lo <= 0 <= hi:
            raise ConfigError(
                f"{source}: mast.{name} must satisfy min <= 0 <= max, got {[lo, hi]!r}"
            )
    for k, h in enumerate(p.mast_heights_m):
        if h + m.height_travel_m[0] <= 0:
            raise ConfigError(
                f"{source}: mast.height_travel_m min {m.height_travel_m[0]!r} puts pulley {k + 1} "
                f"at or below the base (geometry.mast_heights_m[{k}] = {h!r})"
            )
    _positive(c.stiffness_ea_n, f"{source}: cable.stiffness_ea_n")
    if c.damping_n_s_m < 0:
        raise ConfigError(f"{source}: cable.damping_n_s_m must be >= 0, got {c.damping_n_s_m!r}")
    if c.tension_min_n < 0:
        raise ConfigError(f"{source}: cable.tension_min_n must be >= 0, got {c.tension_min_n!r}")
    if not c.tension_min_n < c.tension_max_n:
        raise ConfigError(
            f"{source}: cable.tension_min_n ({c.tension_min_n!r}) must be < "
            f"cable.tension_max_n ({c.tension_max_n!r})"
        )
    for name in ("rate_max_m_s", "accel_max_m_s2"):
        _positive(getattr(w, name), f"{source}: winch.{name}")
    if w.lag_s < 0:
        raise ConfigError(f"{source}: winch.lag_s must be >= 0, got {w.lag_s!r}")
    _validate_anchors(p, source)


def _validate_anchors(p: RobotParams, source: str) -> None:
    """Reject coincident or colinear cable anchors.

    Seen from above, a hanging end-effector is tension-feasible only inside the triangle of the
    effective anchors (pulley minus attachment offset): a degenerate triangle leaves no
    workspace and makes the 3x3 tension solve singular.
    """
    th = np.asarray(p.mast_angles_rad)
    xy = (p.base_radius_m - p.platform_radius_m) * np.stack([np.cos(th), np.sin(th)], axis=1)
    scale = p.base_radius_m - p.platform_radius_m
    for i in range(3):
        for j in range(i + 1, 3):
            if np.linalg.norm(xy[i] - xy[j]) < 1e-6 * scale:
                raise ConfigError(
                    f"{source}: geometry.mast_angles_rad {list(p.mast_angles_rad)!r}: "
                    f"masts {i + 1} and {j + 1} coincide"
                )
    d1, d2 = xy[1] - xy[0], xy[2] - xy[0]
    area2 = abs(d1[0] * d2[1] - d1[1] * d2[0])
    if area2 < 1e-3 * scale**2:
        raise ConfigError(
            f"{source}: geometry.mast_angles_rad {list(p.mast_angles_rad)!r}: the three anchors "
            "are (nearly) colinear seen from above, so no pose is tension-feasible"
        )
