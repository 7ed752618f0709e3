"""Per-episode randomisation of what a real robot has and its model lacks (docs/physics.md §10).

Each range is ``(low, high)`` and is sampled uniformly with the environment's one RNG at every
reset. Multiplicative ranges scale the nominal value; ``(1.0, 1.0)`` switches a factor off and
:meth:`Randomization.none` switches everything off (the nominal robot, ideal sensors).

Defaults and why:

- ``payload_scale`` ±20 %: an unknown payload (on the stiff default cables it sags only
  ~0.03 mm; the tracking error comes from the other factors, docs/physics.md §10).
- ``stiffness_scale`` 0.7–1.3 and ``damping_scale`` 0.5–1.5: rope EA varies with load
  history and construction (steel wire rope ±30 %); damping is rarely known better than ×2.
- ``winch_lag_scale`` 0.5–2: servo drive tuning.
- ``sensor_noise_scale`` 0.5–1.5 of the sensor defaults (motion capture, load cells, encoders).
- ``mast_angle_offset_rad`` ±3 mrad and ``mast_height_offset_m`` ±2 mm: mast calibration error
  (the true mast state differs from the one the model assumes).
- ``vibration_amplitude_m`` 0–0.1 mm at ``vibration_freq_hz`` 3–12 Hz on each winch: the
  gear-mesh fluctuation the paper measured on its tension sensors (§5).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Any

import numpy as np

from ucpr_gym.params import RobotParams
from ucpr_gym.settings import SensorParams

__all__ = ["EpisodeDomain", "Randomization", "VectorRandomization"]

Range = tuple[float, float]


@dataclass(frozen=True)
class Randomization:
    """Ranges sampled at every reset (see the module docstring for the defaults)."""

    payload_scale: Range = (0.8, 1.2)
    stiffness_scale: Range = (0.7, 1.3)
    damping_scale: Range = (0.5, 1.5)
    winch_lag_scale: Range = (0.5, 2.0)
    sensor_noise_scale: Range = (0.5, 1.5)
    mast_angle_offset_rad: Range = (-0.003, 0.003)
    mast_height_offset_m: Range = (-0.002, 0.002)
    vibration_amplitude_m: Range = (0.0, 1e-4)
    vibration_freq_hz: Range = (3.0, 12.0)

    def __post_init__(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            ok = (
                isinstance(v, (tuple, list))
                and len(v) == 2
                and all(
                    isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)
                    for x in v
                )
            )
            if not ok or v[0] > v[1]:
                raise ValueError(
                    f"randomization {f.name} must be (low, high) finite numbers "
                    f"with low <= high, got {v!r}"
                )
            object.__setattr__(self, f.name, (float(v[0]), float(v[1])))
            if f.name.endswith("_scale") and f.name != "sensor_noise_scale" and v[0] <= 0:
                raise ValueError(f"randomization {f.name} must be > 0, got {v!r}")
            if (
                f.name in ("sensor_noise_scale", "vibration_amplitude_m", "vibration_freq_hz")
                and v[0] < 0
            ):
                raise ValueError(f"randomization {f.name} must be >= 0, got {v!r}")

    @classmethod
    def none(cls) -> Randomization:
        """No randomisation: the simulated robot is the nominal one, sensors ideal."""
        return cls(
            **{f.name: (1.0, 1.0) if f.name.endswith("_scale") else (0.0, 0.0) for f in fields(cls)}
            | {"sensor_noise_scale": (0.0, 0.0)}
        )

    def scaled(self, fraction: float) -> Randomization:
        """These ranges shrunk by ``fraction`` (in [0, 1]) toward the nominal robot: each
        ``*_scale`` range toward 1 (``1 + fraction · (x − 1)``), the mast offsets and the
        vibration amplitude toward 0 (``fraction · x``); the vibration frequency is kept (it
        does nothing at zero amplitude). ``scaled(1)`` is these ranges, ``scaled(0)`` the
        nominal robot with nominal sensor noise. A draw consumes the same random numbers at
        every fraction, so that only the values change."""
        f = float(fraction)
        if not 0.0 <= f <= 1.0:
            raise ValueError(f"randomization fraction must be in [0, 1], got {fraction!r}")
        out = {}
        for fld in fields(self):
            lo, hi = getattr(self, fld.name)
            if fld.name.endswith("_scale"):
                out[fld.name] = (1.0 + f * (lo - 1.0), 1.0 + f * (hi - 1.0))
            elif fld.name == "vibration_freq_hz":
                out[fld.name] = (lo, hi)
            else:
                out[fld.name] = (f * lo, f * hi)
        return Randomization(**out)

    @classmethod
    def from_config(cls, value: bool | dict[str, Any] | Randomization | None) -> Randomization:
        """``True``/None → defaults, ``False`` → none, a dict overrides some defaults."""
        if isinstance(value, Randomization):
            return value
        if value is None or value is True:
            return cls()
        if value is False:
            return cls.none()
        if isinstance(value, dict):
            names = {f.name for f in fields(cls)}
            unknown = sorted(set(value) - names)
            if unknown:
                raise ValueError(f"unknown randomization key(s) {unknown}; valid: {sorted(names)}")
            return cls(**{k: tuple(v) for k, v in value.items()})
        raise ValueError(
            f"randomization must be True, False, a dict or Randomization, got {value!r}"
        )

    def sample(
        self, nominal: RobotParams, sensors: SensorParams, rng: np.random.Generator
    ) -> EpisodeDomain:
        """Draw one episode's actual robot, sensors, calibration offsets and vibration."""
        u = {
            f.name: float(rng.uniform(*getattr(self, f.name)))
            for f in fields(self)
            if not f.name.startswith(("mast_", "vibration_"))
        }
        cable, winch = nominal.cable, nominal.winch
        actual = nominal.replace(
            end_effector_mass_kg=nominal.end_effector_mass_kg * u["payload_scale"],
            cable=type(cable)(
                cable.stiffness_ea_n * u["stiffness_scale"],
                cable.damping_n_s_m * u["damping_scale"],
                cable.tension_min_n,
                cable.tension_max_n,
            ),
            winch=type(winch)(
                winch.rate_max_m_s, winch.accel_max_m_s2, winch.lag_s * u["winch_lag_scale"]
            ),
        )
        k = u["sensor_noise_scale"]
        noisy = type(sensors)(*(getattr(sensors, f.name) * k for f in fields(sensors)))
        return EpisodeDomain(
            robot=actual,
            sensors=noisy,
            mast_angle_offset_rad=rng.uniform(*self.mast_angle_offset_rad, 3),
            mast_height_offset_m=rng.uniform(*self.mast_height_offset_m, 3),
            vibration_amplitude_m=rng.uniform(*self.vibration_amplitude_m, 3),
            vibration_freq_hz=rng.uniform(*self.vibration_freq_hz, 3),
            vibration_phase_rad=rng.uniform(0.0, 2 * np.pi, 3),
        )


@dataclass(frozen=True)
class EpisodeDomain:
    """One episode's draw: the simulated robot and the disturbances the model does not know."""

    robot: RobotParams
    sensors: SensorParams
    mast_angle_offset_rad: np.ndarray
    mast_height_offset_m: np.ndarray
    vibration_amplitude_m: np.ndarray
    vibration_freq_hz: np.ndarray
    vibration_phase_rad: np.ndarray

    def vibration_m(self, t_s: float) -> np.ndarray:
        """Winch length disturbance at time ``t_s`` (3,)."""
        return self.vibration_amplitude_m * np.sin(
            2 * np.pi * self.vibration_freq_hz * t_s + self.vibration_phase_rad
        )

    def summary(self) -> dict[str, Any]:
        """The drawn values, for ``info`` and replay."""
        return {
            "end_effector_mass_kg": self.robot.end_effector_mass_kg,
            "stiffness_ea_n": self.robot.cable.stiffness_ea_n,
            "damping_n_s_m": self.robot.cable.damping_n_s_m,
            "winch_lag_s": self.robot.winch.lag_s,
            "mast_angle_offset_rad": self.mast_angle_offset_rad.copy(),
            "mast_height_offset_m": self.mast_height_offset_m.copy(),
            "vibration_amplitude_m": self.vibration_amplitude_m.copy(),
        }


class VectorRandomization:
    """What a batched env adds for its ``randomization``: the ranges each sub-env's next
    episode is drawn from (its single env's), settable (a value
    :meth:`Randomization.from_config` takes), e.g. by a training curriculum; every later reset
    reads it. A subclass names, in ``SETTINGS_ENV``, the attribute holding the single env that
    keeps its settings."""

    SETTINGS_ENV: str

    @property
    def randomization(self) -> Randomization:
        return getattr(self, self.SETTINGS_ENV).randomization

    @randomization.setter
    def randomization(self, value: Any) -> None:
        getattr(self, self.SETTINGS_ENV).randomization = Randomization.from_config(value)
