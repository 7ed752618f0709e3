"""Scripted baselines for ``UCPR-Masts-v0``: fixed masts and the model-based mast planner."""

from __future__ import annotations

import time
from typing import Any

import gymnasium as gym
import numpy as np

from ucpr_gym.masts.planner import MastPlanner

__all__ = ["FixedMasts", "MastPlannerPolicy"]


class FixedMasts:
    """Masts held at their nominal state (action 0): what the cables hit without reconfiguring."""

    def __init__(self, name: str = "fixed_masts"):
        self.name = name

    def reset(self) -> None:
        """Stateless."""

    def act(self, obs: np.ndarray, info: dict[str, Any]) -> np.ndarray:
        return np.zeros(6, dtype=np.float32)


class MastPlannerPolicy:
    """The receding-horizon :class:`~ucpr_gym.masts.planner.MastPlanner` on the env.

    It reads the scene and the reference from the environment at :meth:`reset` (called by
    the evaluation loop after ``env.reset``), decides new mast targets every ``replan_s``
    from the measured mast state (``info["mast_measured"]``) and holds them in between; the
    env's :meth:`~ucpr_gym.envs.masts.v0.UcprMastsEnv.action_for_targets` turns them into actions.
    ``decision_times_s`` collects the wall-clock time of every decision and
    ``setup_times_s`` that of building the planner at every reset. ``planner_cls`` may be
    :class:`~ucpr_gym.masts.route.MastRoutePlanner` (the same interface).

    It decides at the first step of every ``replan_s`` block of control steps it sees: every
    ``replan_s`` when it is asked every control step (v0) or every half-second decision (v1 at
    its default ``decision_hz``); at the first decision inside each block when the env decides
    faster (v1 at 5 Hz: 0.1 s late at worst); at every decision when it decides slower.

    ``cache_plans`` > 0 keeps the planners of that many scenes (keyed by the obstacles) and
    reuses one when a reset replays its scene — for imitation, which revisits the few train
    layouts many times; evaluations leave it 0, so every setup time is a real one.
    """

    def __init__(
        self,
        env: gym.Env,
        replan_s: float = 0.5,
        name: str = "mast_planner",
        planner_cls: Any = MastPlanner,
        cache_plans: int = 0,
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
        self._block = -1
        self.cache_plans = int(cache_plans)
        self._cache: dict[Any, Any] = {}

    def reset(self) -> None:
        e = self.env
        t0 = time.perf_counter()
        key = tuple(e.obstacles)
        if key in self._cache:
            self._planner = self._cache.pop(key)
            self._planner.reset()
        else:
            self._planner = self.planner_cls(
                e.nominal,
                e.obstacles,
                e.generator.p_m,
                e.generator.a_m_s2,
                e.dt,
                **(e.generator.planner_kwargs | self.planner_kwargs),
            )
        if self.cache_plans > 0:
            self._cache[key] = self._planner  # most recent last
            while len(self._cache) > self.cache_plans:
                self._cache.pop(next(iter(self._cache)))
        self.setup_times_s.append(time.perf_counter() - t0)
        self._action = np.zeros(6, dtype=np.float32)
        self._block = -1

    def action_grid_points(self) -> tuple[int, ...] | None:
        """Points per action dimension of the even grid over [−1, 1] the planner's actions lie
        on (``MastRoutePlanner``'s target grid), or ``None`` when they lie on none."""
        points = getattr(self.planner_cls, "action_grid_points", None)
        if points is None:
            return None
        kw = self.planner_kwargs
        return points(**{k: kw[k] for k in ("angle_steps", "height_steps") if k in kw})

    def act(self, obs: np.ndarray, info: dict[str, Any]) -> np.ndarray:
        if self._planner is None:
            raise RuntimeError("call reset() after env.reset() before act()")
        k = int(info.get("k", 0))
        if k // self.replan_steps != self._block:
            self._block = k // self.replan_steps
            t0 = time.perf_counter()
            target = self._planner.decide(k, np.asarray(info["mast_measured"], dtype=float))
            self.decision_times_s.append(time.perf_counter() - t0)
            self._action = self.env.action_for_targets(target).astype(np.float32)
        return self._action.copy()
