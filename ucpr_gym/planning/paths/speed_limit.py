"""The uniform planners' speed limit on a path, found by bisection over full feasibility checks.

A reference of the per-axis planners (:class:`~ucpr_gym.planning.paths.reference.Reference`) run
``speed`` times faster is checked by
:func:`~ucpr_gym.planning.timing.feasibility.check_feasibility`; this module searches the largest
speed that passes without using the speed factors the checks compute (the baseline the
time-optimal timing of :mod:`ucpr_gym.planning.timing.topp` is compared with).
"""

from __future__ import annotations

from ucpr_gym.params import RobotParams
from ucpr_gym.planning.paths.reference import Reference
from ucpr_gym.planning.paths.segments import PiecewisePath
from ucpr_gym.planning.timing.feasibility import check_feasibility
from ucpr_gym.planning.timing.feasibility_results import PlanInfeasibleError

__all__ = ["uniform_speed_limit"]


def uniform_speed_limit(
    path: PiecewisePath, method: str, robot: RobotParams, iters: int = 40
) -> float:
    """Largest speed factor in [1, 64] at which ``Reference(path, method, speed)`` passes
    :func:`check_feasibility`, by ``iters`` bisections (each one full check): the uniform
    planner's limit found without the speed factors the checks compute."""
    lo, hi = 1.0, 64.0
    for _ in range(iters):
        mid = 0.5 * (lo + hi)
        try:
            check_feasibility(Reference(path, method, mid), robot)
            lo = mid
        except PlanInfeasibleError:
            hi = mid
    return lo
