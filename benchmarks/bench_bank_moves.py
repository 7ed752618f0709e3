"""Which moves the bank's layouts need: angle-only and height-only plans against the full one.

Usage: ``.venv/bin/python benchmarks/bench_bank_moves.py [--bank FILE] [N_LAYOUTS] [LEVEL ...]``
(default 30 test layouts of each level 1 2 3). For each layout the whole-loop planner
(:class:`~ucpr_gym.masts.route.MastRoutePlanner`) is rebuilt with the mast heights
held nominal (angle moves only) and with the angles held nominal (height moves only), and each
plan is verified as the bank's generator verifies (clearance and tension margins of the
nominal-model rollout). A layout that neither restricted plan solves needs both kinds of move
(for this planner); the share per level is printed.
"""

from __future__ import annotations

import dataclasses
import sys

import numpy as np

from ucpr_gym.masts.planner import plan_rollout, rollout_margins
from ucpr_gym.masts.route import MastRoutePlanner
from ucpr_gym.masts.scenario_bank import LEVELS, ScenarioBank, make_generator


def solves(gen, robot, obstacles, **kwargs) -> bool:
    """Whether the planner on ``robot`` (its travel) passes the generator's acceptance."""
    planner = MastRoutePlanner(robot, obstacles, gen.p_m, gen.a_m_s2, gen.dt_s, **kwargs)
    masts = plan_rollout(planner, planner.steps)
    clear, tension = rollout_margins(robot, obstacles, gen.p_m, gen.a_m_s2, masts)
    t_min = robot.cable.tension_min_n + gen.tension_margin_n
    return bool(clear.min() >= gen.accept_clearance_m and tension.min() >= t_min)


def main(argv: list[str] | None = None) -> None:
    args = sys.argv[1:] if argv is None else argv
    bank_path = None
    if "--bank" in args:
        i = args.index("--bank")
        bank_path, args = args[i + 1], args[:i] + args[i + 2 :]
    n = int(args[0]) if args else 30
    levels = [int(a) for a in args[1:]] or list(LEVELS)
    bank, gen = ScenarioBank.load(bank_path), make_generator()
    robot, act = gen.robot, gen.planner_kwargs["actuators"]
    mast = robot.mast
    angle_only = dataclasses.replace(robot, mast=dataclasses.replace(mast, height_travel_m=(0, 0)))
    height_only = dataclasses.replace(
        robot, mast=dataclasses.replace(mast, angle_travel_rad=(0, 0))
    )
    for level in levels:
        idx = np.flatnonzero((bank.level == level) & (bank.split == 1))[:n]
        if idx.size == 0:
            continue
        a_ok = h_ok = both = 0
        for j in idx:
            obstacles = bank.layout(int(j))
            a = solves(gen, angle_only, obstacles, height_steps=1, actuators=act)
            h = solves(gen, height_only, obstacles, angle_steps=1, actuators=act)
            a_ok, h_ok, both = a_ok + a, h_ok + h, both + (not a and not h)
        print(
            f"level {level}: {idx.size} test layouts; angle moves alone solve {a_ok}, height "
            f"moves alone {h_ok}, both needed {both} ({100 * both / idx.size:.0f} %)",
            flush=True,
        )


if __name__ == "__main__":
    main()
