"""Pieces shared by the UCPR environments."""

from __future__ import annotations

import gymnasium as gym

__all__ = ["SimEnvMixin"]


class SimEnvMixin:
    """``render`` and ``close`` of an environment that owns a ``UcprSim`` in ``self._sim``."""

    def render(self):
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode")
            return None
        return self._sim.render()

    def close(self) -> None:
        if hasattr(self, "_sim"):
            self._sim.close()
        self._needs_reset = True
