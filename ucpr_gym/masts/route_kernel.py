"""Compiled hot loops of the mast route planner and its rollout (optional numba).

Two loops the scenario bank's generator runs hundreds of thousands of times, each a copy of
one law with the very same floating-point operations in the same order, so that the compiled
result equals numpy's bit for bit (tests compare them; numba does not fuse a*b + c unless
``fastmath`` is on):

- :func:`route_costs_to_go`: the move costs and the backward dynamic programme of
  :meth:`~ucpr_gym.masts.route.MastRoutePlanner._costs_to_go` (numpy there);
- :func:`setpoint_run`: ``n`` samples of the mast set-point law
  (:func:`ucpr_gym.laws.setpoints.setpoint_step`, ``substeps`` steps per sample) towards
  one target, as :func:`~ucpr_gym.masts.planner.plan_rollout` runs it.

Without numba (``pip install numba``, the ``fast`` extra) :data:`AVAILABLE` is False and the
callers use their numpy code.
"""

from __future__ import annotations

import math

import numpy as np

try:
    import numba
except ImportError:  # pragma: no cover - exercised where numba is absent
    numba = None

from ucpr_gym.laws.setpoints import ARRIVE_TOLERANCE

__all__ = ["AVAILABLE", "route_costs_to_go", "setpoint_run"]

AVAILABLE = numba is not None


def _costs(ci, ti, moves, travel, nominal, weights, floor_gap, big):  # noqa: ANN001, ANN202
    n_d, n_a, n_h = ci.shape
    n_m = moves.shape[0]
    w_coll, w_margin, margin_m, w_clear, safe, w_tension, w_nominal = weights
    cost = np.empty((n_d, n_a, n_h, n_m))
    for m in range(n_m):
        da, dh = moves[m, 0], moves[m, 1]
        step_a = 1 if da >= 0 else -1
        step_h = 1 if dh >= 0 else -1
        for a in range(n_a):
            for h in range(n_h):
                ta, th = a + da, h + dh
                valid = 0 <= ta < n_a and 0 <= th < n_h
                ta_c, th_c = min(max(ta, 0), n_a - 1), min(max(th, 0), n_h - 1)
                for d in range(n_d):
                    if not valid:
                        cost[d, a, h, m] = big
                        continue
                    sweep = np.inf
                    for sa in range(0, da + step_a, step_a):
                        ca = min(max(a + sa, 0), n_a - 1)
                        for sh in range(0, dh + step_h, step_h):
                            ch = min(max(h + sh, 0), n_h - 1)
                            sweep = min(sweep, ci[d, ca, ch])
                    t = ti[d, ta_c, th_c]
                    c = w_coll * (1.0 if sweep <= 0.0 else 0.0)
                    c = c + w_margin * (1.0 if sweep < margin_m else 0.0)
                    c = c + w_clear * (safe - sweep) / safe
                    c = c + w_tension * t
                    c = c + w_coll * (1.0 if t > floor_gap else 0.0)
                    c = c + travel[m, 0]
                    c = c + travel[m, 1]
                    c = c + w_nominal * nominal[ta_c, th_c]
                    cost[d, a, h, m] = c
    q = np.empty_like(cost)
    v_next = np.zeros((n_a, n_h))
    for d in range(n_d - 1, -1, -1):
        v = np.empty((n_a, n_h))
        for a in range(n_a):
            for h in range(n_h):
                best = np.inf
                for m in range(n_m):
                    ta = min(max(a + moves[m, 0], 0), n_a - 1)
                    th = min(max(h + moves[m, 1], 0), n_h - 1)
                    x = cost[d, a, h, m] + v_next[ta, th]
                    q[d, a, h, m] = x
                    best = min(best, x)
                v[a, h] = best
        v_next = v
    return q


def _run(pos, vel, target, rate, accel, h, substeps, n, tol):  # noqa: ANN001, ANN202
    out = np.empty((n, pos.shape[0]))
    p, v0 = pos.copy(), vel.copy()
    for k in range(n):
        rest_all = True
        for j in range(p.shape[0]):
            if p[j] != target[j] or v0[j] != 0.0:
                rest_all = False
        if not rest_all:
            for _ in range(substeps):
                for j in range(p.shape[0]):
                    a = accel[j]
                    e = target[j] - p[j]
                    adt = a * h
                    vd = math.copysign(min(rate[j], math.sqrt(2.0 * a * abs(e))), e)
                    v = v0[j] + max(-adt, min(adt, vd - v0[j]))
                    step = v * h
                    arrive = (
                        (e > 0 and step >= e)
                        or (e < 0 and step <= e)
                        or (abs(e) < tol and abs(v) <= adt)
                    )
                    if e == 0.0 and v0[j] == 0.0:
                        continue
                    if arrive:
                        p[j], v0[j] = target[j], 0.0
                    else:
                        p[j], v0[j] = p[j] + step, v
        out[k] = p
    return out, p, v0


if AVAILABLE:
    _costs = numba.njit(cache=True, nogil=True)(_costs)
    _run = numba.njit(cache=True, nogil=True)(_run)


def route_costs_to_go(
    ci: np.ndarray,
    ti: np.ndarray,
    moves: np.ndarray,
    travel: np.ndarray,
    nominal: np.ndarray,
    weights: tuple[float, ...],
    floor_gap_n: float,
    big: float,
) -> np.ndarray:
    """Cost-to-go (D, A, H, M) of every move from the interval clearances ``ci`` and tension
    deficits ``ti`` (D, A, H), the moves (M, 2) in grid steps, their travel costs (M, 2), the
    nominal-offset term (A, H) and the weights (collision, margin, margin_m, clearance, safe,
    tension, nominal)."""
    return _costs(
        np.ascontiguousarray(ci, dtype=float),
        np.ascontiguousarray(ti, dtype=float),
        np.ascontiguousarray(moves, dtype=np.int64),
        np.ascontiguousarray(travel, dtype=float),
        np.ascontiguousarray(nominal, dtype=float),
        tuple(float(x) for x in weights),
        float(floor_gap_n),
        float(big),
    )


def setpoint_run(
    pos: np.ndarray,
    vel: np.ndarray,
    target: np.ndarray,
    rate: np.ndarray,
    accel: np.ndarray,
    dt_s: float,
    substeps: int,
    n: int,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Positions (n, k) after each of ``n`` samples of ``substeps`` set-point steps of
    ``dt_s`` towards ``target`` from ``pos``, ``vel`` (k,), and the final pos and vel."""
    f = np.ascontiguousarray
    return _run(
        f(pos, dtype=float),
        f(vel, dtype=float),
        f(target, dtype=float),
        f(rate, dtype=float),
        f(accel, dtype=float),
        float(dt_s),
        int(substeps),
        int(n),
        ARRIVE_TOLERANCE,
    )
