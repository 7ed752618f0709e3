"""Scripted baselines for ``UCPR-v0``: zero correction and a PID on the measured error."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

__all__ = ["FeedbackController", "ZeroCorrection", "tracking_baselines"]


class ZeroCorrection:
    """The planner's feedforward alone (action 0): what planning without feedback achieves."""

    def __init__(self, name: str = "zero"):
        self.name = name

    def reset(self) -> None:
        """Stateless."""

    def act(self, obs: np.ndarray, info: dict[str, Any]) -> np.ndarray:
        return np.zeros(3, dtype=np.float32)


class FeedbackController:
    """PID on the measured Cartesian tracking error, on top of the feedforward.

    ``δp = −(k_p e + k_i ∫e dt + k_d ė)`` with e = ``info["measured_error_m"]`` (the motion
    capture error, noisy and delayed like the observation). The env's action is the rate of
    its correction, so the controller sends ``(δp − δ_now) / (rate_max · dt)`` (clipped), with
    δ_now = ``info["correction_m"]``. The integral is clamped to the correction range
    (anti-windup). Works with ``action_mode="cartesian"``.

    Default gains (k_p = 0, k_i = 3 /s, k_d = 0) were tuned on UCPR-v0's defaults by a grid
    over k_p ∈ {0, 0.05, 0.1, 0.2, 0.5}, k_i ∈ {2, …, 20} on seeds 100-107 for the best
    return: with stiff cables any proportional share feeds motion-capture noise straight into
    the cable tension (ripple and slack), so the tuned controller is a pure integrator.
    """

    def __init__(self, dt_s: float, max_correction_m: float, max_rate_m_s: float,
                 kp: float = 0.0, ki: float = 3.0, kd: float = 0.0, name: str = "pid"):
        if not (dt_s > 0 and max_correction_m > 0 and max_rate_m_s > 0):
            raise ValueError(f"dt_s, max_correction_m and max_rate_m_s must be > 0, got {dt_s}, "
                             f"{max_correction_m}, {max_rate_m_s}")
        self.name = name
        self.dt_s, self.max_correction_m = float(dt_s), float(max_correction_m)
        self.max_step_m = float(max_rate_m_s) * self.dt_s
        self.kp, self.ki, self.kd = float(kp), float(ki), float(kd)
        self.reset()

    @classmethod
    def for_env(cls, env: gym.Env, **gains: float) -> FeedbackController:
        """A controller with the control period and action scale of ``env``."""
        base = env.unwrapped
        if getattr(base, "action_mode", "cartesian") != "cartesian":
            raise ValueError("FeedbackController needs action_mode='cartesian', got "
                             f"{base.action_mode!r}")
        return cls(base.dt, base.max_correction_m, base.max_correction_rate_m_s, **gains)

    def reset(self) -> None:
        self._integral = np.zeros(3)
        self._prev: np.ndarray | None = None

    def act(self, obs: np.ndarray, info: dict[str, Any]) -> np.ndarray:
        e = np.asarray(info["measured_error_m"], dtype=float)
        limit = self.max_correction_m / self.ki if self.ki > 0 else np.inf
        self._integral = np.clip(self._integral + e * self.dt_s, -limit, limit)
        de = np.zeros(3) if self._prev is None else (e - self._prev) / self.dt_s
        self._prev = e
        dp = -(self.kp * e + self.ki * self._integral + self.kd * de)
        now = np.asarray(info.get("correction_m", np.zeros(3)), dtype=float)
        return np.clip((dp - now) / self.max_step_m, -1.0, 1.0).astype(np.float32)


def tracking_baselines(env: gym.Env) -> list[Any]:
    """Every scripted baseline for a ``UCPR-v0`` instance (same interface)."""
    out: list[Any] = [ZeroCorrection()]
    if getattr(env.unwrapped, "action_mode", "cartesian") == "cartesian":
        out.append(FeedbackController.for_env(env))
    return out
