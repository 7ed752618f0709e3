"""Scripted baselines for ``UCPR-Masts-v0``: fixed masts and the model-based mast planner."""

from __future__ import annotations

import time
from typing import Any

import gymnasium as gym
import numpy as np

from ucpr_gym.planning.mast_planner import MastPlanner

__all__ = ["FixedMasts", "MastPlannerPolicy", "mast_baselines"]


class FixedMasts:
    """Masts held at their nominal state (action 0): what the cables hit without reconfiguring."""

    def __init__(self, name: str = "fixed_masts"):
        self.name = name

    def reset(self) -> None:
        """Stateless."""

    def act(self, obs: np.ndarray, info: dict[str, Any]) -> np.ndarray:
        return np.zeros(6, dtype=np.float32)


class MastPlannerPolicy:
    """The receding-horizon :class:`~ucpr_gym.planning.mast_planner.MastPlanner` on the env.

    It reads the scene and the reference from the environment at :meth:`reset` (called by
    the evaluation loop after ``env.reset``), decides new mast targets every ``replan_s``
    from the measured mast state (``info["mast_measured"]``) and holds them in between; the
    env's :meth:`~ucpr_gym.envs.masts.UcprMastsEnv.action_for_targets` turns them into actions.
    ``decision_times_s`` collects the wall-clock time of every decision and
    ``setup_times_s`` that of building the planner at every reset. ``planner_cls`` may be
    :class:`~ucpr_gym.planning.mast_route.MastRoutePlanner` (the same interface).
    """

    def __init__(
        self,
        env: gym.Env,
        replan_s: float = 0.5,
        name: str = "mast_planner",
        planner_cls: Any = MastPlanner,
        **planner_kwargs: Any,
    ):
        self.env, self.name = env.unwrapped, name
        self.planner_cls = planner_cls
        self.replan_steps = max(1, round(replan_s / self.env.dt))
        self.planner_kwargs = planner_kwargs
        self.decision_times_s: list[float] = []
        self.setup_times_s: list[float] = []
        self._planner: MastPlanner | None = None
        self._action = np.zeros(6, dtype=np.float32)

    def reset(self) -> None:
        e = self.env
        t0 = time.perf_counter()
        self._planner = self.planner_cls(
            e.nominal,
            e.obstacles,
            e.generator.p_m,
            e.generator.a_m_s2,
            e.dt,
            **(e.generator.planner_kwargs | self.planner_kwargs),
        )
        self.setup_times_s.append(time.perf_counter() - t0)
        self._action = np.zeros(6, dtype=np.float32)

    def act(self, obs: np.ndarray, info: dict[str, Any]) -> np.ndarray:
        if self._planner is None:
            raise RuntimeError("call reset() after env.reset() before act()")
        k = int(info.get("k", 0))
        if k % self.replan_steps == 0:
            t0 = time.perf_counter()
            target = self._planner.decide(k, np.asarray(info["mast_measured"], dtype=float))
            self.decision_times_s.append(time.perf_counter() - t0)
            self._action = self.env.action_for_targets(target).astype(np.float32)
        return self._action.copy()


def mast_baselines(env: gym.Env) -> list[Any]:
    """Every scripted baseline for a ``UCPR-Masts-v0`` instance (same interface)."""
    return [FixedMasts(), MastPlannerPolicy(env)]
