"""Pieces shared by the UCPR environments."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np

from ucpr_gym.envs.horizon import SpecFollowsHorizon

__all__ = ["SimEnvMixin"]


class SimEnvMixin(SpecFollowsHorizon):
    """``render``, ``close`` and reset-option checks of an env that owns a ``UcprSim``
    in ``self._sim``; its ``spec.max_episode_steps`` is its ``episode_steps``."""

    def _checked_action(self, action: np.ndarray) -> np.ndarray:
        """The action clipped to [-1, 1]; raises before reset, after close, on a wrong shape
        or a non-finite value (nothing is changed then)."""
        if self._needs_reset:
            self._sim.client  # noqa: B018 - clear error after close
            raise RuntimeError("call reset() before step() (the episode has ended or not begun)")
        a = np.asarray(action, dtype=float)
        shape = self.action_space.shape
        if a.shape != shape:
            raise ValueError(f"action must have shape {shape}, got {a.shape}")
        if not np.all(np.isfinite(a)):
            raise ValueError(f"action must be finite, got {a.tolist()}")
        return np.clip(a, -1.0, 1.0)

    def _settle(self, domain: Any, rest_length_m: np.ndarray, p_guess_m: np.ndarray) -> Any:
        """Reset the simulator at rest where the *actual* robot of ``domain`` hangs on the
        nominal start command ``rest_length_m``; draw the reference. Returns the sim state."""
        from ucpr_gym.model.statics import equilibrium_position

        d = domain
        p0 = equilibrium_position(
            d.robot, rest_length_m, p_guess_m, d.mast_angle_offset_rad, d.mast_height_offset_m
        )
        state = self._sim.reset(p0, d.mast_angle_offset_rad, d.mast_height_offset_m, robot=d.robot)
        if self.render_mode is not None:
            self._sim.set_reference_path(self.reference.sample(self.reference.times(0.05))[0])
        return state

    def _reset_options(
        self, options: dict[str, Any] | None, allowed: Sequence[str]
    ) -> dict[str, Any]:
        """A copy of ``options``; raises if the env is closed or a key is unknown."""
        self._sim.client  # noqa: B018 - clear error after close
        options = dict(options or {})
        unknown = sorted(set(options) - set(allowed))
        if unknown:
            raise ValueError(f"unknown reset option(s) {unknown}; valid: {list(allowed)}")
        return options

    def render(self):
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode")
            return None
        return self._sim.render()

    def close(self) -> None:
        if hasattr(self, "_sim"):
            self._sim.close()
        self._needs_reset = True
