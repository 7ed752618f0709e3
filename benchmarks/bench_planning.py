"""Time to sample the whole paper loop at 1 kHz per planner, and inverse dynamics over it.

    python benchmarks/bench_planning.py [--repeats 7]

Prints the median of ``--repeats`` runs (after one warm-up). Everything is vectorised: no
Python loop per sample.
"""

from __future__ import annotations

import argparse

from timing import median_s

from ucpr_gym.model.dynamics import inverse_dynamics
from ucpr_gym.model.kinematics import make_q
from ucpr_gym.params import default_robot
from ucpr_gym.planning.paths.reference import METHODS, Reference
from ucpr_gym.planning.paths.segments import paper_path


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=7)
    args = parser.parse_args()
    robot, path = default_robot(), paper_path()
    print(f"paper loop ({path.duration_s:g} s) at 1 kHz, median of {args.repeats} runs")
    print(
        f"{'method':>10} | {'samples':>7} | {'sample p,v,a,j':>14} | {'inverse dyn.':>12} "
        f"| {'per sample':>10}"
    )
    for method in METHODS:
        ref = Reference(path, method)
        t = ref.times(1e-3)
        t_sample = median_s(lambda ref=ref, t=t: ref.sample(t), args.repeats)
        p, _, a, _ = ref.sample(t)
        q, qdd = make_q(p), make_q(a)
        t_dyn = median_s(lambda q=q, qdd=qdd: inverse_dynamics(robot, q, qdd), args.repeats)
        per = (t_sample + t_dyn) / t.size
        print(
            f"{method:>10} | {t.size:>7} | {1e3 * t_sample:>11.2f} ms | {1e3 * t_dyn:>9.2f} ms "
            f"| {1e6 * per:>7.3f} µs"
        )


if __name__ == "__main__":
    main()
