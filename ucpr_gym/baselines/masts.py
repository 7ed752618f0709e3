"""Scripted baselines for ``UCPR-Masts-v0``/``-v1``: fixed masts and the model-based mast planner.

Both act on a batch of robots, as the ``UCPR-v0`` controllers of :mod:`.tracking` do: a
baseline built on a native vector env (``gymnasium.make_vec(id, num_envs=N)``, the batched
backend) has N rows, :meth:`act_batch` maps the batched ``info`` (arrays (N, ...)) to actions
(N, 6) and ``reset(mask)`` restarts the rows of ``mask`` (after the env reset them). Built on a
single env it is the batch of one, with the single-env interface ``reset()`` /
``act(obs, info)``; one law serves both backends.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import gymnasium as gym
import numpy as np

from ucpr_gym.envs.masts.vector_v0 import UcprMastsVectorEnv
from ucpr_gym.masts.planner import MastPlanner

__all__ = ["FixedMasts", "MastPlannerPolicy", "mast_scenes"]


def mast_scenes(env: Any) -> tuple[Any, int, Callable[[int], tuple]]:
    """What a mast baseline reads of ``env`` (a single ``UCPR-Masts`` env, wrapped or not, or
    its native vector env): the single env holding the settings and the nominal model (the
    vector env's template), the number of rows N and row i's current obstacles."""
    base = env.unwrapped
    if isinstance(base, UcprMastsVectorEnv):
        return base.env, base.num_envs, lambda i: tuple(base.obstacles[i])
    return base, 1, lambda i: tuple(base.obstacles)


def _rows(mask: np.ndarray | None, n: int) -> np.ndarray:
    """The row indices of ``mask`` (None: every row)."""
    return np.arange(n) if mask is None else np.flatnonzero(np.asarray(mask, dtype=bool))


class FixedMasts:
    """Masts held at their nominal state (action 0): what the cables hit without reconfiguring."""

    def __init__(self, name: str = "fixed_masts", num_envs: int = 1):
        self.name, self.num_envs = name, int(num_envs)

    def reset(self, mask: np.ndarray | None = None) -> None:
        """Stateless."""

    def act_batch(self, obs: Any, info: dict[str, Any]) -> np.ndarray:
        return np.zeros((self.num_envs, 6), dtype=np.float32)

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

    On a native vector env every row has its own planner (of its sub-env's scene, read at
    ``reset(mask)``), held action and block, and decides from its row of ``info["k"]`` and
    ``info["mast_measured"]`` exactly as the single env's policy does from its own.

    ``cache_plans`` > 0 keeps the planners of that many scenes (keyed by the obstacles) and
    reuses one when a reset replays its scene — for imitation, which revisits the few train
    layouts many times; evaluations leave it 0, so every setup time is a real one. A planner
    in use by a row is out of the cache (a receding-horizon planner holds a target), so two
    rows on one scene have two planners.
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
        self.env, self.num_envs, self._scene = mast_scenes(env)
        self.name = name
        self.planner_cls = planner_cls
        self.replan_steps = max(1, round(replan_s / self.env.dt))
        self.planner_kwargs = planner_kwargs
        self.decision_times_s: list[float] = []
        self.setup_times_s: list[float] = []
        n = self.num_envs
        self._planners: list[Any] = [None] * n
        self._keys: list[Any] = [None] * n
        self._actions = np.zeros((n, 6), dtype=np.float32)
        self._blocks = np.full(n, -1, dtype=np.int64)
        self.cache_plans = int(cache_plans)
        self._cache: dict[Any, Any] = {}

    def _planner_for(self, key: tuple) -> Any:
        """A planner of the scene ``key``: the cache's (reset) or a new one."""
        if key in self._cache:
            planner = self._cache.pop(key)
            planner.reset()
            return planner
        e = self.env
        return self.planner_cls(
            e.nominal,
            key,
            e.generator.p_m,
            e.generator.a_m_s2,
            e.dt,
            **(e.generator.planner_kwargs | self.planner_kwargs),
        )

    def _release(self, i: int) -> None:
        """Row i's planner back into the cache (most recent last), the oldest dropped."""
        planner, self._planners[i] = self._planners[i], None
        if planner is None or self.cache_plans <= 0:
            return
        self._cache.pop(self._keys[i], None)
        self._cache[self._keys[i]] = planner
        while len(self._cache) > self.cache_plans:
            self._cache.pop(next(iter(self._cache)))

    def reset(self, mask: np.ndarray | None = None) -> None:
        """Restart the rows of ``mask`` (None: every row) on their sub-envs' new scenes."""
        for i in _rows(mask, self.num_envs):
            t0 = time.perf_counter()
            self._release(i)
            key = self._scene(i)
            self._planners[i], self._keys[i] = self._planner_for(key), key
            self.setup_times_s.append(time.perf_counter() - t0)
            self._actions[i] = 0.0
            self._blocks[i] = -1

    def action_grid_points(self) -> tuple[int, ...] | None:
        """Points per action dimension of the even grid over [−1, 1] the planner's actions lie
        on (``MastRoutePlanner``'s target grid), or ``None`` when they lie on none."""
        points = getattr(self.planner_cls, "action_grid_points", None)
        if points is None:
            return None
        kw = self.planner_kwargs
        return points(**{k: kw[k] for k in ("angle_steps", "height_steps") if k in kw})

    def act_batch(self, obs: Any, info: dict[str, Any]) -> np.ndarray:
        """Actions (N, 6) from the batched ``info`` (``k`` (N,), ``mast_measured`` (N, 6))."""
        k = np.asarray(info.get("k", np.zeros(self.num_envs)), dtype=np.int64).reshape(-1)
        measured = np.asarray(info["mast_measured"], dtype=float).reshape(self.num_envs, 6)
        for i in range(self.num_envs):
            planner = self._planners[i]
            if planner is None:
                raise RuntimeError("call reset() after env.reset() before act()")
            block = int(k[i]) // self.replan_steps
            if block != self._blocks[i]:
                self._blocks[i] = block
                t0 = time.perf_counter()
                target = planner.decide(int(k[i]), measured[i])
                self.decision_times_s.append(time.perf_counter() - t0)
                self._actions[i] = self.env.action_for_targets(target).astype(np.float32)
        return self._actions.copy()

    def act(self, obs: np.ndarray, info: dict[str, Any]) -> np.ndarray:
        """The single env's action (6,): :meth:`act_batch` of the batch of one."""
        batch = {"k": np.array([int(info.get("k", 0))]), "mast_measured": info["mast_measured"]}
        return self.act_batch(obs, batch)[0]
