"""A whole-loop mast planner: per-mast dynamic programming over a grid, one lookup per decision.

:class:`~ucpr_gym.masts.planner.MastPlanner` looks 3 s ahead and scores one move; with
two or three obstacles it often sees a collision only when every move is too late (a height
move takes 4 s) and then scores every candidate 0. The reference and the scene are known
before the episode starts, so :class:`MastRoutePlanner` plans the whole loop once:

- per mast i (cable i depends only on mast i), a grid of (Δθ_i, ΔH_i) states spanning the
  travel (``angle_steps`` × ``height_steps``); a move between decisions (every
  ``decision_s``) may change the state by as many grid steps as the rate and acceleration
  limits reach in ``decision_s`` (trapezoidal move from rest, ``reach_fraction`` of it);
- the cost of a move during decision interval d: a collision (``collision_cost``), the
  clearance deficit below ``safe_clearance_m`` (min over the interval's reference samples and
  the grid states between the two ends, i.e. the cable's sweep), the tension deficit of that
  mast's state with the other masts nominal (statics plus the reference acceleration, 3×3
  solve), travel and the offset from nominal (the nominal state has the most tension margin);
- a state whose tension (that mast moved, the others nominal) lies below T_min +
  ``tension_floor_n`` costs a collision (a slack cable is as bad as a touched obstacle);
- backward dynamic programming gives, for every interval and state, the cost-to-go of every
  move (``q``).

Cost of building the programme: the clearances are computed capped at ``safe_clearance_m``
(the costs read nothing above it; :func:`segment_clearance` then skips every segment whose
bounding-cylinder gap is larger), and the grid's tensions, which do not depend on the
obstacles, are cached per robot, reference and grid, so a scenario generator that builds
hundreds of planners for one reference solves them once; so is the programme of a mast whose
cable no obstacle comes near (its clearances all at the cap: the obstacle-free programme).
With numba installed the capped clearances (:mod:`~ucpr_gym.masts.clearance_kernel`) and
the move costs and backward pass (:mod:`~ucpr_gym.masts.route_kernel`) run compiled, with
the same floating-point operations, so the tables are the same bytes.

:meth:`MastRoutePlanner.decide` snaps the measured masts to the grid, takes each mast's
``top_k`` best moves and returns the combination with the smallest total cost whose tensions
stay in [T_min + ``tension_margin_n``, T_max] along the move (all three masts together, the
one coupling the per-mast programmes miss); it is a table lookup and one small 3×3 batch.
The interface is :class:`MastPlanner`'s (``decide(k, masts_now)``, ``reset()``, ``limits``,
``p``, ``dt``; both are built on :class:`~ucpr_gym.masts.mast_model.MastPlannerBase`), so
:func:`~ucpr_gym.masts.planner.plan_rollout` runs it unchanged.
"""

from __future__ import annotations

import hashlib
import itertools
from collections.abc import Sequence

import numpy as np

from ucpr_gym.geometry import Obstacle
from ucpr_gym.masts import route_kernel
from ucpr_gym.masts.clearance import segment_clearance
from ucpr_gym.masts.mast_model import MastPlannerBase, mast_ramp, mast_tensions
from ucpr_gym.params import RobotParams
from ucpr_gym.settings import ActuatorParams

__all__ = ["ANGLE_STEPS", "HEIGHT_STEPS", "MastRoutePlanner", "ramp_reach"]

#: Default grid over each mast's travel: angle and height points.
ANGLE_STEPS, HEIGHT_STEPS = 19, 21

_ITERS = 16  # golden-section iterations (0.618^16 of a cable: < 0.3 mm)
_CACHE_SIZE = 12  # tension grids kept (3 masts x a few references)
_DEFICITS: dict[tuple, np.ndarray] = {}
_CLEAR_PROGRAMMES: dict[tuple, np.ndarray] = {}  # programmes of masts no obstacle comes near


def ramp_reach(duration_s: float, rate: np.ndarray, accel: np.ndarray) -> np.ndarray:
    """Distance a set-point covers from rest in ``duration_s`` (accelerate, then cruise)."""
    t_acc = rate / accel
    return np.where(
        duration_s < t_acc, 0.5 * accel * duration_s**2, rate * duration_s - 0.5 * rate * t_acc
    )


class MastRoutePlanner(MastPlannerBase):
    """Whole-loop dynamic programme for the mast targets (see the module docstring).

    Args:
        robot: the nominal model.
        obstacles: the scene.
        reference_p_m, reference_a_m_s2: (N, 3) reference sampled every ``dt_s`` from t = 0.
        dt_s: sample period of the reference.
        decision_s: time between decisions.
        angle_steps, height_steps: grid over each mast's travel.
        sample_s: reference sampling of the clearance and tension checks.
        safe_clearance_m: clearance below which a deficit is charged.
        collision_cost, clearance_cost, tension_cost: weights per interval of a collision, of
            the relative clearance deficit and of the tension deficit (per N).
        margin_m, margin_cost: a clearance below ``margin_m`` costs ``margin_cost`` per
            interval (a near miss is almost a collision).
        travel_cost, nominal_cost: per unit of normalised move / offset from nominal.
        tension_margin_n: tension above T_min below which a deficit is charged.
        tension_floor_n: tension above T_min below which a state costs a collision (in the
            programme, the other masts nominal) and a decision is refused unless nothing
            else is left (all three masts): the randomised robot (payload ±20 %, cable
            dynamics) goes slack on plans that keep less (measured in the PyBullet env).
        reach_fraction: share of the reachable distance a grid move may use.
        top_k: moves per mast combined in :meth:`decide`.
        actuators: the simulator's actuator settings (default ``ActuatorParams()``).
    """

    def __init__(
        self,
        robot: RobotParams,
        obstacles: Sequence[Obstacle],
        reference_p_m: np.ndarray,
        reference_a_m_s2: np.ndarray,
        dt_s: float,
        decision_s: float = 0.5,
        angle_steps: int = ANGLE_STEPS,
        height_steps: int = HEIGHT_STEPS,
        sample_s: float = 0.1,
        safe_clearance_m: float = 0.04,
        collision_cost: float = 100.0,
        margin_m: float = 0.02,
        margin_cost: float = 20.0,
        clearance_cost: float = 1.0,
        tension_cost: float = 3.0,
        travel_cost: float = 0.05,
        nominal_cost: float = 0.02,
        tension_margin_n: float = 6.0,
        tension_floor_n: float = 0.0,
        reach_fraction: float = 0.9,
        top_k: int = 3,
        actuators: ActuatorParams | None = None,
    ):
        super().__init__(
            robot,
            obstacles,
            reference_p_m,
            reference_a_m_s2,
            dt_s,
            tension_margin_n,
            top_k,
            actuators,
        )
        lim = self.limits
        self.steps = max(1, round(decision_s / dt_s))  # reference samples per decision
        self.n_dec = max(1, -(-(len(self.p) - 1) // self.steps))
        self.angles = np.linspace(lim.low[0], lim.high[0], angle_steps)
        self.heights = np.linspace(lim.low[3], lim.high[3], height_steps)
        if not 0.0 <= tension_floor_n <= tension_margin_n:
            raise ValueError(
                f"tension_floor_n must be in [0, tension_margin_n={tension_margin_n}], got "
                f"{tension_floor_n!r}"
            )
        self.floor_gap_n = tension_margin_n - tension_floor_n  # deficit at the floor
        reach = reach_fraction * ramp_reach(self.steps * dt_s, lim.rate, lim.accel)
        ja = int(reach[0] // (self.angles[1] - self.angles[0])) if angle_steps > 1 else 0
        jh = int(reach[3] // (self.heights[1] - self.heights[0])) if height_steps > 1 else 0
        self.moves = np.array(
            list(itertools.product(range(-ja, ja + 1), range(-jh, jh + 1)))
        )  # (M, 2) grid steps
        stride = max(1, round(sample_s / dt_s))
        self._w = dict(
            collision=collision_cost,
            clearance=clearance_cost,
            tension=tension_cost,
            travel=travel_cost,
            nominal=nominal_cost,
            safe=safe_clearance_m,
            margin=margin_cost,
            margin_m=margin_m,
        )
        self.q = np.stack([self._programme(i, stride) for i in range(3)])  # (3, D, A, H, M)

    @staticmethod
    def action_grid_points(
        angle_steps: int = ANGLE_STEPS, height_steps: int = HEIGHT_STEPS
    ) -> tuple[int, ...]:
        """Points per action dimension (θ1..3, H1..3) of the grid every target lies on: the
        grid spans the travel evenly and the env's actions scale the travel linearly to
        [−1, 1] (:func:`~ucpr_gym.envs.masts.task_v0.targets_from_action`), so a target is
        action ``−1 + 2 j/(n − 1)`` (:mod:`ucpr_gym.training.sb3.action_grid`)."""
        return (angle_steps,) * 3 + (height_steps,) * 3

    def reset(self) -> None:
        """Stateless between decisions (the programme is fixed per scene)."""

    # --- the programme -----------------------------------------------------------------------

    def _interval_samples(self, stride: int) -> list[np.ndarray]:
        last = len(self.p) - 1
        out = []
        for d in range(self.n_dec):
            lo, hi = d * self.steps, min((d + 1) * self.steps, last)
            out.append(np.unique(np.r_[np.arange(lo, hi, stride), hi]))
        return out

    def _programme(self, i: int, stride: int) -> np.ndarray:
        """Cost-to-go of every move (D, A, H, M) for mast i."""
        robot, w = self.robot, self._w
        n_a, n_h = len(self.angles), len(self.heights)
        th = robot.mast_angles_rad[i] + self.angles
        pul = np.stack(
            np.broadcast_arrays(
                (robot.base_radius_m * np.cos(th))[:, None],
                (robot.base_radius_m * np.sin(th))[:, None],
                robot.mast_heights_m[i] + self.heights[None, :],
            ),
            axis=-1,
        )  # (A, H, 3)
        samples = self._interval_samples(stride)
        ks = np.unique(np.concatenate(samples))
        pos = {k: j for j, k in enumerate(ks)}
        b = self.p[ks] + self.offsets[i]  # (K, 3)
        if self.obstacles:
            clear = segment_clearance(
                b[None, None], pul[:, :, None], self.obstacles, _ITERS, cap_m=w["safe"]
            ).min(-1)  # (A, H, K), capped at the safe clearance (all the costs read)
        else:
            clear = np.full((n_a, n_h, len(ks)), np.inf)
        deficit = self._grid_deficit(i, ks)  # (A, H, K)
        ci = np.stack([clear[..., [pos[k] for k in s]].min(-1) for s in samples], 0)  # (D,A,H)
        ti = np.stack([deficit[..., [pos[k] for k in s]].max(-1) for s in samples], 0)
        # a move may end late (the set-points brake into their targets): charge the interval
        # after it too
        ci = np.minimum(np.minimum(ci, np.concatenate([ci[1:], ci[-1:]])), w["safe"])
        if not np.all(ci == w["safe"]):
            return self._costs_to_go(ci, ti)
        # no obstacle near this cable: the obstacle-free programme, the same for every scene
        key = (
            hashlib.sha1(ti.tobytes()).hexdigest(),
            ci.shape,
            repr(sorted(w.items())),
            self.moves.tobytes(),
            self.floor_gap_n,
            self.angles.tobytes(),
            self.heights.tobytes(),
        )
        hit = _CLEAR_PROGRAMMES.get(key)
        if hit is None:
            hit = self._costs_to_go(ci, ti)
            hit.setflags(write=False)
            if len(_CLEAR_PROGRAMMES) >= _CACHE_SIZE:
                _CLEAR_PROGRAMMES.pop(next(iter(_CLEAR_PROGRAMMES)))
            _CLEAR_PROGRAMMES[key] = hit
        return hit

    def _costs_to_go(self, ci: np.ndarray, ti: np.ndarray) -> np.ndarray:
        """The programme (D, A, H, M) of one mast from its interval clearances and tension
        deficits (D, A, H)."""
        w = self._w
        n_a, n_h = len(self.angles), len(self.heights)
        big = 1e9
        n_m = len(self.moves)
        cost = np.full((self.n_dec, n_a, n_h, n_m), big)
        ia, ih = np.meshgrid(np.arange(n_a), np.arange(n_h), indexing="ij")
        a_scale, h_scale = max(abs(self.angles).max(), 1e-9), max(abs(self.heights).max(), 1e-9)
        nominal = np.abs(self.angles)[:, None] / a_scale + np.abs(self.heights)[None, :] / h_scale
        if route_kernel.AVAILABLE:  # the same operations compiled (the same results)
            travel = np.array(
                [
                    [
                        w["travel"]
                        * (
                            abs(da) * (self.angles[1] - self.angles[0]) / a_scale
                            if n_a > 1
                            else 0.0
                        ),
                        w["travel"]
                        * (
                            abs(dh) * (self.heights[1] - self.heights[0]) / h_scale
                            if n_h > 1
                            else 0.0
                        ),
                    ]
                    for da, dh in self.moves
                ]
            ).reshape(-1, 2)
            weights = (
                w["collision"],
                w["margin"],
                w["margin_m"],
                w["clearance"],
                w["safe"],
                w["tension"],
                w["nominal"],
            )
            return route_kernel.route_costs_to_go(
                ci, ti, self.moves, travel, nominal, weights, self.floor_gap_n, big
            )
        for m, (da, dh) in enumerate(self.moves):
            ta, tho = ia + da, ih + dh
            valid = (ta >= 0) & (ta < n_a) & (tho >= 0) & (tho < n_h)
            ta_c, th_c = np.clip(ta, 0, n_a - 1), np.clip(tho, 0, n_h - 1)
            sweep = np.full(ci.shape, np.inf)  # min over the grid states the move sweeps
            step_a, step_h = (1 if da >= 0 else -1), (1 if dh >= 0 else -1)
            for sa in range(0, da + step_a, step_a):
                for sh in range(0, dh + step_h, step_h):
                    ca = np.clip(ia + sa, 0, n_a - 1)
                    ch = np.clip(ih + sh, 0, n_h - 1)
                    sweep = np.minimum(sweep, ci[:, ca, ch])
            c = (
                w["collision"] * (sweep <= 0.0)
                + w["margin"] * (sweep < w["margin_m"])
                + w["clearance"] * (w["safe"] - sweep) / w["safe"]
                + w["tension"] * ti[:, ta_c, th_c]
                + w["collision"] * (ti[:, ta_c, th_c] > self.floor_gap_n)
                + w["travel"]
                * (abs(da) * (self.angles[1] - self.angles[0]) / a_scale if n_a > 1 else 0.0)
                + w["travel"]
                * (abs(dh) * (self.heights[1] - self.heights[0]) / h_scale if n_h > 1 else 0.0)
                + w["nominal"] * nominal[ta_c, th_c]
            )
            cost[..., m] = np.where(valid, c, big)
        q_all = np.empty_like(cost)
        v_next = np.zeros((n_a, n_h))
        for d in range(self.n_dec - 1, -1, -1):
            ta = np.clip(ia[..., None] + self.moves[:, 0], 0, n_a - 1)
            tho = np.clip(ih[..., None] + self.moves[:, 1], 0, n_h - 1)
            q_all[d] = cost[d] + v_next[ta, tho]
            v_next = q_all[d].min(-1)
        return q_all

    def _grid_deficit(self, i: int, ks: np.ndarray) -> np.ndarray:
        """Tension deficit (A, H, K) of mast i's grid states (the other masts nominal) at the
        reference samples ``ks``: independent of the obstacles, so computed once per robot,
        reference and grid and reused by every planner of the same reference (a scenario
        generator builds hundreds)."""
        key = (
            repr(self.robot),
            hashlib.sha1(self.p[ks].tobytes() + self.acc[ks].tobytes()).hexdigest(),
            self.angles.tobytes(),
            self.heights.tobytes(),
            self.t_min,
            i,
        )
        hit = _DEFICITS.get(key)
        if hit is None:
            masts = np.zeros((len(self.angles), len(self.heights), len(ks), 6))
            masts[..., i] = self.angles[:, None, None]
            masts[..., 3 + i] = self.heights[None, :, None]
            tension = mast_tensions(self.robot, self.p[ks], self.acc[ks], masts)
            hit = self._deficit(tension).max(-1)
            hit.setflags(write=False)
            if len(_DEFICITS) >= _CACHE_SIZE:
                _DEFICITS.pop(next(iter(_DEFICITS)))
            _DEFICITS[key] = hit
        return hit

    # --- decisions ---------------------------------------------------------------------------

    def _deficit(self, tension: np.ndarray) -> np.ndarray:
        """How far (N) each tension lies outside [T_min + margin, T_max]; 0 inside."""
        return np.maximum(
            np.maximum(self.t_min - tension, tension - self.robot.cable.tension_max_n), 0.0
        )

    def _snap(self, value: float, grid: np.ndarray) -> int:
        return int(np.argmin(np.abs(grid - value)))

    def decide(self, k: int, masts_now: np.ndarray) -> np.ndarray:
        """The target configuration (6,) at reference sample ``k`` from ``masts_now`` (6,)."""
        now = np.asarray(masts_now, dtype=float)
        d = min(max(int(k), 0) // self.steps, self.n_dec - 1)
        options, costs = [], []
        for i in range(3):
            a0, h0 = self._snap(now[i], self.angles), self._snap(now[3 + i], self.heights)
            qv = self.q[i, d, a0, h0]
            best = np.argsort(qv)[: self.top_k]
            ta = np.clip(a0 + self.moves[best, 0], 0, len(self.angles) - 1)
            th = np.clip(h0 + self.moves[best, 1], 0, len(self.heights) - 1)
            options.append(np.stack([self.angles[ta], self.heights[th]], -1))  # (top_k, 2)
            costs.append(qv[best])
        ii, jj, kk = (
            g.ravel() for g in np.meshgrid(*[np.arange(len(c)) for c in costs], indexing="ij")
        )
        targets = np.stack(
            [
                options[0][ii, 0],
                options[1][jj, 0],
                options[2][kk, 0],
                options[0][ii, 1],
                options[1][jj, 1],
                options[2][kk, 1],
            ],
            -1,
        )  # (C, 6)
        total = costs[0][ii] + costs[1][jj] + costs[2][kk]
        last = len(self.p) - 1
        idx = np.minimum(k + np.arange(1, 2 * self.steps + 1, max(1, self.steps // 5)), last)
        tau = (idx - k) * self.dt
        lim = self.limits
        path = mast_ramp(now, targets, tau, lim.rate, lim.accel)  # (C, n, 6)
        tension = mast_tensions(self.robot, self.p[idx], self.acc[idx], path)
        deficit = self._deficit(tension).max(axis=(-1, -2))
        refused = 1e6 * (deficit > 0) + 1e7 * (deficit > self.floor_gap_n)
        c = int(np.argmin(total + self._w["tension"] * 10.0 * deficit + refused))
        return targets[c].copy()
