"""Run time of ``ucpr plan --method topp`` on the paper loop, and what the timing buys.

    python benchmarks/bench_topp.py [--repeats 3]

Prints the median of ``--repeats`` runs (after one warm-up that also imports toppra) of the
library call ``time_optimal`` and of the whole command (1 kHz checks, CSV), then the loop's
durations: the fixed 80 s, the uniform-speed minimum of each per-axis planner found by
bisecting ``speed`` against the 1 kHz actuator check, the time-optimal timing and its smoothed
versions, each with its max |dT/dt| (1 kHz differences) and the limiting constraint.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import tempfile
from pathlib import Path

from timing import median_s

from ucpr_gym.cli import main as ucpr
from ucpr_gym.params import default_robot
from ucpr_gym.planning.paths.reference import Reference
from ucpr_gym.planning.paths.segments import paper_path
from ucpr_gym.planning.paths.speed_limit import uniform_speed_limit
from ucpr_gym.planning.timing.feasibility import (
    check_feasibility,
    max_tension_rate,
)
from ucpr_gym.planning.timing.topp import time_optimal
from ucpr_gym.planning.timing.topp_smooth import smooth


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    robot, path = default_robot(), paper_path()
    lib = median_s(lambda: time_optimal(path, robot), args.repeats)
    with tempfile.TemporaryDirectory() as tmp:
        out = str(Path(tmp) / "topp.csv")
        argv = ["plan", "--method", "topp", "--out", out]
        with contextlib.redirect_stdout(io.StringIO()):
            cli = median_s(lambda: ucpr(argv), args.repeats)
    print(
        f"\nmedian of {args.repeats} runs: time_optimal() {lib:.3f} s, `ucpr plan --method topp` "
        f"{cli:.3f} s (paper loop, 2000 grid intervals)\n"
    )
    print(f"{'timing':>26} | {'duration [s]':>12} | {'max |dT/dt| [N/s]':>17} | limiting")
    rows = [("fixed (paper)", Reference(path, "quintic"), "")]
    for method in ("quintic", "cycloid", "double_s"):
        speed = uniform_speed_limit(path, method, robot)
        ref = Reference(path, method, speed)
        worst = check_feasibility(ref, robot).worst.quantity
        rows.append((f"{method} uniform minimum", ref, worst))
    plan = time_optimal(path, robot)
    share: dict[str, float] = {}
    for t0, t1, name in plan.active_constraints():
        share[name] = share.get(name, 0.0) + t1 - t0
    active = ", ".join(f"{k} {v:.2f} s" for k, v in sorted(share.items()))
    rows.append(("topp (time-optimal)", plan, active))
    for window in (0.02, 0.05):
        sm = smooth(plan, window)
        rows.append((f"topp smoothed {1e3 * window:g} ms", sm, f"slow-down x{sm.smoothing[1]:.4f}"))
    for name, ref, why in rows:
        rate, _ = max_tension_rate(ref, robot)
        print(f"{name:>26} | {ref.duration_s:12.4f} | {rate:17.1f} | {why}")


if __name__ == "__main__":
    main()
