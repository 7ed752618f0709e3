"""Smoothing the bang-bang time-optimal timing: a filtered ṡ, then a uniform slow-down.

The time-optimal s̈ switches between limits at grid points, so the tensions jump there (their
rate is bounded only by the grid). :func:`smooth` convolves each piece's ṡ(t) (rest to rest
between corners) twice with a box of ``window_s``: s̈ becomes continuous and s⃛ bounded, the
arc length is kept exactly (the kernel has unit mass), every piece gets ``2·window_s`` longer
and still starts and ends at rest with s̈ = 0. The filtered timing can exceed a limit where the
optimum ran along it, so it is then run uniformly slower by the factor that the 1 kHz check of
:func:`~ucpr_gym.planning.timing.feasibility.feasibility` gives. The cost is the duration increase.
"""

from __future__ import annotations

import numpy as np

from ucpr_gym.checks import check_positive
from ucpr_gym.planning.timing.feasibility import feasibility
from ucpr_gym.planning.timing.topp import ToppPlan
from ucpr_gym.planning.timing.topp_constraints import LIMIT_FRACTION

__all__ = ["smooth"]


def _piece(plan: ToppPlan, s0: float, s1: float, window_s: float, h: float):
    t0, t1 = np.interp([s0, s1], plan.s_m, plan.t_nodes_s)
    n = max(int(np.ceil((t1 - t0) / h)), 2)
    dt = (t1 - t0) / n
    t = np.linspace(t0, t1, n + 1)
    sd = plan.at_speed(1.0).path_state(np.clip(t, 0.0, plan.optimal_duration_s))[1]
    nw = max(int(round(window_s / dt)), 1)
    box = np.full(nw, 1.0 / nw)
    f = np.convolve(np.convolve(sd, box), box)  # support grows by 2 (nw − 1) samples
    nz = np.flatnonzero(f > 0)
    f = f[max(nz[0] - 1, 0) : nz[-1] + 2]
    f[0] = f[-1] = 0.0
    s = np.concatenate([[0.0], np.cumsum(0.5 * dt * (f[1:] + f[:-1]))])
    f *= (s1 - s0) / s[-1]  # exact arc length (the resampled integral is O(dt²) off)
    s *= (s1 - s0) / s[-1]
    keep = np.concatenate([[True], np.diff(s) > 0])
    return s0 + s[keep], f[keep]


def smooth(plan: ToppPlan, window_s: float = 0.02, rate_hz: float = 1000.0) -> ToppPlan:
    """A smoothed, still feasible version of ``plan`` (at its own speed 1), see module doc.

    The returned plan's ``smoothing`` attribute holds (window_s, slow-down factor applied).
    """
    window_s = check_positive("smoothing window (s)", window_s)
    h = min(1e-3, window_s / 10)
    corners = plan.apath.corners()
    s_all, sd_all = [np.zeros(1)], [np.zeros(1)]
    for s0, s1 in zip(corners[:-1], corners[1:], strict=True):
        s, sd = _piece(plan, s0, s1, window_s, h)
        s_all.append(s[1:])
        sd_all.append(sd[1:])
    s_m, sd = np.concatenate(s_all), np.concatenate(sd_all)
    limit = np.interp(s_m, plan.s_m, plan.sd_limit_m_s)
    trial = ToppPlan(plan.path, plan.robot, plan.limits, s_m, sd, limit)
    t = np.union1d(trial.times(1.0 / rate_hz), trial.scaled_path.vertex_times_s)
    p, v, a, _ = trial.sample(t)
    res = feasibility(
        plan.robot,
        t,
        p,
        v,
        a,
        trial.scaled_path.vertex_times_s,
        tension_margin_n=plan.limits.tension_margin_n,
    )
    k = min(1.0, LIMIT_FRACTION * res.speed_factor)
    return ToppPlan(plan.path, plan.robot, plan.limits, s_m, k * sd, limit, 1.0, (window_s, k))
