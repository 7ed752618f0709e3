"""Seeded obstacle scenarios for ``UCPR-Masts-v0``: hard for fixed masts, solvable by moving them.

Where obstacles go (what a real cell would have between its masts and the work area): floor-
standing boxes (turned about Z) and vertical cylinders whose top reaches just above a cable.
Each obstacle is aimed at one cable: a cable i, a reference time t* ≥ ``lead_s`` and a fraction
s ∈ [0.35, 0.7] are drawn among those whose cable point (from the end-effector, *masts
nominal*) lies ≥ 3 cm + ``start_clearance_m`` from the cables of the first ``lead_s``, and that
point is put inside the obstacle (3 cm to 6 cm half-width, less if the aim point is nearer the
start cables), at least half the obstacle's half-width from its
sides and 2-6 cm below its top (so the fixed masts collide even with the payload sag and mast
calibration errors of domain randomisation). An obstacle is redrawn (a *geometric* rejection)
unless it

- keeps ``ee_margin_m`` from every end-effector reference position plus the platform (a
  collision of the end-effector itself, which no mast motion can fix),
- stays inside radius R − 6 cm (clear of the mast poles and their rails at every mast angle),
- keeps ``start_clearance_m`` from the nominal cables during the first ``lead_s`` (the masts
  start nominal and need time to move),
- keeps 2 cm from the other obstacles' bounding circles,
- sits below the pulleys (its top 4 cm under the nominal mast height H).

A full layout is then accepted only if the scripted planner solves it (a *planner* rejection
otherwise): :func:`~ucpr_gym.masts.planner.plan_rollout` runs the planner from the
nominal masts over the whole reference on the nominal model, and every cable must keep
``accept_clearance_m`` from every obstacle and every tension T_min + ``tension_margin_n``
(the rollout stops at the first stretch of 100 samples that fails: the decision is the same).
The geometric checks run cheapest first. :attr:`ScenarioGenerator.stats` counts both kinds of
rejection (docs/design.md §4 gives the rate of the defaults).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np

from ucpr_gym.geometry import Box, Cylinder, Obstacle, Sphere, point_distance
from ucpr_gym.masts.clearance import segment_clearance
from ucpr_gym.masts.mast_model import pulleys
from ucpr_gym.masts.planner import MastPlanner, plan_rollout, rollout_margins
from ucpr_gym.model.kinematics import attachment_offsets
from ucpr_gym.params import RobotParams

__all__ = ["Scenario", "ScenarioGenerator", "obstacles_from_config", "obstacle_to_config"]


_MIN_HALF_WIDTH_M = 0.03
_REACH = 2.3  # bound of (offset + bounding radius) / smallest half-width: 0.5 + hypot(1, 1.5)


@dataclass(frozen=True)
class Scenario:
    """One accepted layout and what the generator measured on it (nominal model)."""

    obstacles: tuple[Obstacle, ...]
    nominal_min_clearance_m: float
    planned_min_clearance_m: float
    planned_min_tension_n: float
    attempts: int
    #: the planner's rollout (N, 6) at every reference sample (the verified plan)
    masts: np.ndarray | None = field(default=None, compare=False, repr=False)


@dataclass
class GeneratorStats:
    accepted: int = 0
    geometric_rejections: int = 0
    planner_rejections: int = 0

    @property
    def planner_rejection_rate(self) -> float:
        """Share of complete layouts the planner could not solve."""
        n = self.accepted + self.planner_rejections
        return self.planner_rejections / n if n else 0.0


@dataclass
class ScenarioGenerator:
    """Draw solvable obstacle layouts for one reference (sampled every ``dt_s`` from t = 0).

    Args:
        robot: the nominal model.
        p_m, a_m_s2: (N, 3) reference positions and accelerations.
        dt_s: sample period (the env's control period).
        n_obstacles: (min, max) obstacles per layout.
        lead_s: earliest aimed collision time (the masts need time to move).
        planner_kwargs: passed to :class:`MastPlanner`; ``replan_s`` its decision period.
        accept_clearance_m, tension_margin_n: what the planner's rollout must keep.
        max_tries: layouts tried before giving up (RuntimeError).
        planner_cls: the verifying planner (:class:`MastPlanner` or one with its interface).
        quantise: applied to a drawn layout before it is verified (e.g. rounding to what a
            bank stores), or None.
        clearance_cap_m: if given, :meth:`verify` reports clearances capped there (the
            acceptance needs only clearances below it; far segments are then skipped).
    """

    robot: RobotParams
    p_m: np.ndarray
    a_m_s2: np.ndarray
    dt_s: float
    n_obstacles: tuple[int, int] = (1, 2)
    lead_s: float = 1.0
    planner_kwargs: dict[str, Any] = field(default_factory=dict)
    replan_s: float = 0.5
    accept_clearance_m: float = 0.015
    tension_margin_n: float = 1.0
    ee_margin_m: float = 0.03
    start_clearance_m: float = 0.02
    max_tries: int = 100
    stats: GeneratorStats = field(default_factory=GeneratorStats)
    planner_cls: Callable[..., Any] = MastPlanner
    quantise: Callable[[Sequence[Obstacle]], Sequence[Obstacle]] | None = None
    clearance_cap_m: float | None = None

    def __post_init__(self) -> None:
        lo, hi = self.n_obstacles
        if not (isinstance(lo, int) and isinstance(hi, int) and 1 <= lo <= hi):
            raise ValueError(
                f"n_obstacles must be (min, max) ints with 1 <= min <= max, got "
                f"{self.n_obstacles!r}"
            )
        self._offsets = attachment_offsets(self.robot)
        self._pulleys = pulleys(self.robot, np.zeros(6))
        self._k_lead = min(int(round(self.lead_s / self.dt_s)), len(self.p_m) - 1)
        self._start_b = self.p_m[: self._k_lead + 1, None, :] + self._offsets  # masts nominal

    def planner(self, obstacles: Sequence[Obstacle]) -> Any:
        return self.planner_cls(
            self.robot, obstacles, self.p_m, self.a_m_s2, self.dt_s, **self.planner_kwargs
        )

    def verify(self, obstacles: Sequence[Obstacle]) -> tuple[float, float, float]:
        """(nominal min clearance, planned min clearance, planned min tension) of a layout."""
        return self._verify(obstacles, stop_early=False)[:3]

    def _verify(
        self, obstacles: Sequence[Obstacle], stop_early: bool
    ) -> tuple[float, float, float, np.ndarray | None]:
        """:meth:`verify` and the planner's rollout (None if the fixed masts clear the layout).
        With ``stop_early`` the rollout stops at the first stretch of samples whose clearance
        or tension fails the acceptance (the rollout is None and the planned margins are
        those up to there: the layout is rejected either way, and an accepted layout's
        rollout and margins are those of the whole rollout)."""
        zero = np.zeros((len(self.p_m), 6))
        cap = self.clearance_cap_m
        nominal, _ = rollout_margins(self.robot, obstacles, self.p_m, self.a_m_s2, zero, cap)
        if nominal.min() > 0.0:  # the fixed masts clear it: rejected whatever the planner does
            return float(nominal.min()), float(nominal.min()), np.inf, None
        t_min = self.robot.cable.tension_min_n + self.tension_margin_n
        failed: list[tuple[float, float]] = []

        def check(lo: int, hi: int, masts: np.ndarray) -> bool:
            p, a = self.p_m[lo:hi], self.a_m_s2[lo:hi]
            clear, tension = rollout_margins(self.robot, obstacles, p, a, masts, cap)
            if clear.min() >= self.accept_clearance_m and tension.min() >= t_min:
                return True
            failed.append((float(clear.min()), float(tension.min())))
            return False

        steps = max(1, int(round(self.replan_s / self.dt_s)))
        masts = plan_rollout(self.planner(obstacles), steps, check=check if stop_early else None)
        if masts is None:
            return float(nominal.min()), *failed[0], None
        clear, tension = rollout_margins(self.robot, obstacles, self.p_m, self.a_m_s2, masts, cap)
        return float(nominal.min()), float(clear.min()), float(tension.min()), masts

    def sample(self, rng: np.random.Generator) -> Scenario:
        """One layout that the fixed masts hit and the planner solves."""
        t_min = self.robot.cable.tension_min_n + self.tension_margin_n
        for attempt in range(1, self.max_tries + 1):
            n = int(rng.integers(self.n_obstacles[0], self.n_obstacles[1] + 1))
            obstacles: list[Obstacle] = []
            for _ in range(50 * n):
                if len(obstacles) == n:
                    break
                o = self._draw(rng)
                if self._fits(o, obstacles):
                    obstacles.append(o)
                else:
                    self.stats.geometric_rejections += 1
            if len(obstacles) < n:
                continue
            if self.quantise is not None:
                obstacles = list(self.quantise(obstacles))
            nominal, planned, tension, masts = self._verify(obstacles, stop_early=True)
            if nominal <= 0.0 and planned >= self.accept_clearance_m and tension >= t_min:
                self.stats.accepted += 1
                return Scenario(tuple(obstacles), nominal, planned, tension, attempt, masts)
            self.stats.planner_rejections += 1
        raise RuntimeError(f"no solvable obstacle layout in {self.max_tries} tries")

    @cached_property
    def _aims(self) -> tuple[np.ndarray, np.ndarray]:
        """The aim table :meth:`_draw` reads, built on the first draw (an env that draws its
        layouts from a scenario bank never needs it)."""
        return self._targets()

    def _targets(self) -> tuple[np.ndarray, np.ndarray]:
        """Aim points: nominal cable points at fractions s of every cable and sample from
        ``lead_s`` on, with their distance to the nominal cables of the first ``lead_s``."""
        s = np.linspace(0.35, 0.7, 8)
        b = self.p_m[self._k_lead :, None, :] + self._offsets  # (n, cable, 3)
        pts = b[:, :, None, :] + s[:, None] * (self._pulleys[:, None, :] - b[:, :, None, :])
        start_b = self.p_m[: self._k_lead + 1, None, :] + self._offsets
        seg_a = start_b.reshape(-1, 3)
        seg_d = np.broadcast_to(self._pulleys, start_b.shape).reshape(-1, 3) - seg_a
        flat = pts.reshape(-1, 3)
        rel = flat[:, None, :] - seg_a
        u = np.clip(np.sum(rel * seg_d, -1) / np.sum(seg_d * seg_d, -1), 0.0, 1.0)
        dist = np.linalg.norm(rel - u[..., None] * seg_d, axis=-1).min(axis=1)
        return flat, dist

    def _draw(self, rng: np.random.Generator) -> Obstacle:
        pts, dist = self._aims
        ok = np.flatnonzero(dist >= _REACH * _MIN_HALF_WIDTH_M + self.start_clearance_m)
        if ok.size == 0:
            raise RuntimeError(
                "the reference never takes a cable far enough from where it "
                "starts: no obstacle can be aimed at it"
            )
        j = ok[int(rng.integers(ok.size))]
        c = pts[j]
        w_max = min(0.06, (dist[j] - self.start_clearance_m) / _REACH)
        w = rng.uniform(_MIN_HALF_WIDTH_M, w_max)  # smallest half-width
        r, phi = rng.uniform(0.0, 0.5 * w), rng.uniform(0.0, 2 * np.pi)
        cx, cy = c[0] + r * np.cos(phi), c[1] + r * np.sin(phi)
        top = c[2] + rng.uniform(0.02, 0.06)
        if rng.uniform() < 0.5:
            return Box(
                (cx, cy, top / 2),
                (w, w * rng.uniform(1.0, 1.5), top / 2),
                float(rng.uniform(-np.pi / 2, np.pi / 2)),
            )
        return Cylinder((cx, cy, top / 2), w, top)

    def _fits(self, o: Obstacle, others: Sequence[Obstacle]) -> bool:
        """Whether ``o`` passes the geometric checks (module docstring), cheapest first (the
        result does not depend on the order)."""
        reach = _bounding_radius(o)
        center = np.asarray(o.center_m)
        if np.hypot(*center[:2]) + reach > self.robot.base_radius_m - 0.06:
            return False
        if 2 * center[2] > min(self.robot.mast_heights_m) - 0.04:
            return False
        if not all(
            np.hypot(*(center[:2] - np.asarray(p.center_m)[:2]))
            >= reach + _bounding_radius(p) + 0.02
            for p in others
        ):
            return False
        body = self.robot.platform_radius_m + self.robot.platform_offset_m + self.ee_margin_m
        if point_distance(o, self.p_m).min() < body:
            return False
        # capped at the threshold: only segments that may come nearer are searched
        start = segment_clearance(self._start_b, self._pulleys, [o], cap_m=self.start_clearance_m)
        return bool(start.min() >= self.start_clearance_m)


def _bounding_radius(o: Obstacle) -> float:
    if isinstance(o, Box):
        return float(np.hypot(o.half_extents_m[0], o.half_extents_m[1]))
    if isinstance(o, Cylinder):
        return float(o.radius_m)
    return float(o.radius_m)


def obstacle_to_config(o: Obstacle) -> dict[str, Any]:
    """A plain dict (YAML/JSON-able) describing ``o``; :func:`obstacles_from_config` inverts."""
    if isinstance(o, Box):
        return {
            "type": "box",
            "center_m": list(o.center_m),
            "half_extents_m": list(o.half_extents_m),
            "yaw_rad": o.yaw_rad,
        }
    if isinstance(o, Cylinder):
        return {
            "type": "cylinder",
            "center_m": list(o.center_m),
            "radius_m": o.radius_m,
            "height_m": o.height_m,
        }
    return {"type": "sphere", "center_m": list(o.center_m), "radius_m": o.radius_m}


def obstacles_from_config(items: Sequence[Any]) -> tuple[Obstacle, ...]:
    """Obstacles from Obstacle objects or dicts as :func:`obstacle_to_config` writes them."""
    kinds = {"box": Box, "cylinder": Cylinder, "sphere": Sphere}
    out: list[Obstacle] = []
    for k, item in enumerate(items):
        if isinstance(item, (Box, Cylinder, Sphere)):
            out.append(item)
            continue
        if not isinstance(item, dict) or item.get("type") not in kinds:
            raise ValueError(
                f"obstacle {k} must be an Obstacle or a dict with 'type' in "
                f"{sorted(kinds)}, got {item!r}"
            )
        args = {key: v for key, v in item.items() if key != "type"}
        try:
            out.append(kinds[item["type"]](**args))
        except TypeError as exc:
            raise ValueError(f"obstacle {k}: {exc}") from None
    return tuple(out)
