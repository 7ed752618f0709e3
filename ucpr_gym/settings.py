"""Simulator settings that are not robot parameters: physics step, actuators, sensors, camera.

Frozen dataclasses validated on construction; every error names the field and the bad value.
The defaults and why they were chosen:

- ``physics_dt_s = 1e-3``: the stiffest mode is the end-effector on its three cables,
  ``ω ≲ sqrt(3 EA / (L m_e)) ≈ 420 rad/s`` for EA = 1e5 N, L ≈ 0.56 m, m_e = 3 kg, so
  ``ω·dt ≈ 0.4``, well inside the semi-implicit Euler limit of 2; a perturbed robot settles
  without trouble up to EA = 4e6 N at this step (checked), so randomising EA is safe.
- Mast accelerations (not in the robot YAML): 2 rad/s² for the gear drive and 0.5 m/s² for the
  cylinder, so a full-speed start takes 0.25 s resp. 0.1 s — typical of a geared servo on a
  rail and an industrial hydraulic cylinder; without them the rate-limited set-point would
  jump in velocity and the position servo would hit its force limit at every start.
- Sensors: tension σ = 0.2 N (0.1 % of a 200 N load cell's range, typical of an inline S-beam
  cell with a 24-bit amplifier); motion capture σ = 0.2 mm (optical systems such as
  OptiTrack/Vicon quote 0.1–0.3 mm RMS on a small volume); mast angle σ = 5e-5 rad (a 17-bit
  absolute encoder has a 4.8e-5 rad step); cylinder height σ = 1e-5 m (magnetostrictive
  position transducers resolve ~1–10 µm).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

__all__ = ["ActuatorParams", "RenderParams", "SensorParams", "SimParams"]


def _check_positive(obj: object, *names: str) -> None:
    for name in names:
        v = getattr(obj, name)
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v <= 0:
            raise ValueError(f"{type(obj).__name__}.{name} must be a finite number > 0, got {v!r}")


def _check_nonnegative(obj: object, *names: str) -> None:
    for name in names:
        v = getattr(obj, name)
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v < 0:
            raise ValueError(f"{type(obj).__name__}.{name} must be a finite number >= 0, got {v!r}")


@dataclass(frozen=True)
class ActuatorParams:
    """Actuator settings the robot YAML does not hold.

    Attributes:
        mast_angle_accel_max_rad_s2: acceleration limit of the gear drive's set-point.
        mast_height_accel_max_m_s2: acceleration limit of the cylinder's set-point.
        mast_position_gain: PyBullet position-motor gain (0, 1]; 1 is a dead-beat servo.
        mast_velocity_gain: PyBullet velocity-motor gain (0, 1].
    """

    mast_angle_accel_max_rad_s2: float = 2.0
    mast_height_accel_max_m_s2: float = 0.5
    mast_position_gain: float = 0.5
    mast_velocity_gain: float = 1.0

    def __post_init__(self) -> None:
        _check_positive(self, *(f.name for f in fields(self)))
        for name in ("mast_position_gain", "mast_velocity_gain"):
            if getattr(self, name) > 1:
                raise ValueError(
                    f"ActuatorParams.{name} must be in (0, 1], got {getattr(self, name)!r}"
                )


@dataclass(frozen=True)
class SensorParams:
    """Sensor noise standard deviations (Gaussian, independent per channel and read).

    ``SensorParams.ideal()`` is the zero-noise mode.
    """

    tension_noise_n: float = 0.2
    position_noise_m: float = 2e-4
    mast_angle_noise_rad: float = 5e-5
    mast_height_noise_m: float = 1e-5

    def __post_init__(self) -> None:
        _check_nonnegative(self, *(f.name for f in fields(self)))

    @classmethod
    def ideal(cls) -> SensorParams:
        """All noise zero: readings equal the true values."""
        return cls(0.0, 0.0, 0.0, 0.0)


@dataclass(frozen=True)
class SimParams:
    """Physics settings.

    Attributes:
        physics_dt_s: physics step (default 1 ms).
        solver_iterations: PyBullet constraint-solver iterations (mast motors only; no
            contacts exist).
        actuators: mast set-point limits and servo gains.
    """

    physics_dt_s: float = 1e-3
    solver_iterations: int = 10
    actuators: ActuatorParams = ActuatorParams()

    def __post_init__(self) -> None:
        _check_positive(self, "physics_dt_s")
        if self.physics_dt_s > 0.01:
            raise ValueError(
                f"SimParams.physics_dt_s must be <= 0.01 s for stable cables, "
                f"got {self.physics_dt_s!r}"
            )
        it = self.solver_iterations
        if isinstance(it, bool) or not isinstance(it, int) or it < 1:
            raise ValueError(f"SimParams.solver_iterations must be an int >= 1, got {it!r}")
        if not isinstance(self.actuators, ActuatorParams):
            raise ValueError(f"SimParams.actuators must be ActuatorParams, got {self.actuators!r}")

    def substeps(self, control_dt_s: float) -> int:
        """Physics steps per control step; the control period must be a multiple of the step.

        Raises:
            ValueError: if ``control_dt_s`` is not a positive multiple of ``physics_dt_s``.
        """
        if (
            isinstance(control_dt_s, bool)
            or not isinstance(control_dt_s, (int, float))
            or not math.isfinite(control_dt_s)
            or control_dt_s <= 0
        ):
            raise ValueError(f"control_dt_s must be a finite number > 0, got {control_dt_s!r}")
        n = round(control_dt_s / self.physics_dt_s)
        if n < 1 or abs(n * self.physics_dt_s - control_dt_s) > 1e-9 * control_dt_s:
            raise ValueError(
                f"control_dt_s={control_dt_s!r} is not a multiple of "
                f"physics_dt_s={self.physics_dt_s!r}"
            )
        return n


@dataclass(frozen=True)
class RenderParams:
    """Camera and image settings for ``render()``.

    Attributes:
        width_px, height_px: image size.
        target_m: point the camera looks at.
        distance_m, yaw_deg, pitch_deg: orbit camera about the target.
        fov_deg: vertical field of view.
        cable_radius_m: drawn radius of the cables (visual only).
    """

    width_px: int = 320
    height_px: int = 240
    target_m: tuple[float, float, float] = (0.0, 0.0, 0.3)
    distance_m: float = 1.3
    yaw_deg: float = 30.0
    pitch_deg: float = -20.0
    fov_deg: float = 60.0
    cable_radius_m: float = 0.004

    def __post_init__(self) -> None:
        for name in ("width_px", "height_px"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or not 1 <= v <= 4096:
                raise ValueError(f"RenderParams.{name} must be an int in [1, 4096], got {v!r}")
        _check_positive(self, "distance_m", "fov_deg", "cable_radius_m")
        t = self.target_m
        if len(t) != 3 or not all(isinstance(v, (int, float)) and math.isfinite(v) for v in t):
            raise ValueError(f"RenderParams.target_m must be 3 finite numbers, got {t!r}")
        for name in ("yaw_deg", "pitch_deg"):
            if not math.isfinite(getattr(self, name)):
                raise ValueError(f"RenderParams.{name} must be finite, got {getattr(self, name)!r}")
