"""Cost of one full-robot physics substep against bare ``stepSimulation`` of the same scene.

Both are measured in one run on the same simulator, in alternating blocks (median of the
blocks), so machine load affects them alike:

- bare: ``pybullet.stepSimulation`` of the scene (robot, mast motors active, no cable forces);
- full: ``UcprSim.step(cmd, n_substeps=N)``: per substep one joint-state read, the cable law for
  three cables, winch and mast set-point updates, one motor/force call and the step;
- api floor: the same three PyBullet calls per substep (read, forces, step) with no Python
  physics in between: what any per-substep cable model costs at least through this API;
- env-like: a 50 Hz control step (20 substeps) plus ``state()``, ``clearance()`` with two
  obstacles (a sphere and a box) and a noisy ``read_sensors()``, per substep.

Usage: ``python benchmarks/bench_sim.py [--substeps 5000] [--rounds 9]``
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time

import numpy as np

from ucpr_gym.geometry import Box, Sphere
from ucpr_gym.sim import UcprSim
from ucpr_gym.sim._pybullet import pybullet


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--substeps", type=int, default=5000, help="substeps per block")
    ap.add_argument("--rounds", type=int, default=9, help="alternating blocks of each kind")
    args = ap.parse_args(argv)
    n = args.substeps
    sim = UcprSim(
        obstacles=(Sphere((0.3, 0.3, 0.2), 0.05), Box((-0.3, 0.0, 0.1), (0.05, 0.05, 0.1)))
    )
    cid = sim._cid
    rng = np.random.default_rng(0)
    bare, full, env, floor = [], [], [], []
    body, joints = sim._body, list(range(9))
    forces = [0.0] * 9
    for _ in range(args.rounds):
        st = sim.reset()
        cmd = st.rest_length_m + 1e-4  # the winches move: a non-trivial substep
        t0 = time.perf_counter()
        for _ in range(n):
            pybullet.stepSimulation(physicsClientId=cid)
        bare.append((time.perf_counter() - t0) / n)

        sim.reset()
        t0 = time.perf_counter()
        for _ in range(n):
            pybullet.getJointStates(body, joints, physicsClientId=cid)
            pybullet.setJointMotorControlArray(
                body, joints, pybullet.TORQUE_CONTROL, forces=forces, physicsClientId=cid
            )
            pybullet.stepSimulation(physicsClientId=cid)
        floor.append((time.perf_counter() - t0) / n)

        sim.reset()
        t0 = time.perf_counter()
        sim.step(cmd, n_substeps=n)
        full.append((time.perf_counter() - t0) / n)

        sim.reset()
        t0 = time.perf_counter()
        for _ in range(n // 20):
            sim.step(cmd, n_substeps=20)
            st = sim.state()
            sim.clearance(st)
            sim.read_sensors(rng, st)
        env.append((time.perf_counter() - t0) / (n // 20 * 20))
    sim.close()
    b, f, e, fl = (statistics.median(x) * 1e6 for x in (bare, full, env, floor))
    print(f"blocks: {args.rounds} x {n} substeps each, alternating (median shown)")
    print(f"bare stepSimulation      : {b:7.2f} us/substep  ({1e6 / b:8.0f} substeps/s)")
    print(
        f"api floor (3 calls)      : {fl:7.2f} us/substep  ({1e6 / fl:8.0f} substeps/s)  "
        f"ratio {fl / b:.2f}"
    )
    print(
        f"full robot substep       : {f:7.2f} us/substep  ({1e6 / f:8.0f} substeps/s)  "
        f"ratio {f / b:.2f} (goal <= 1.5)"
    )
    print(
        f"env-like 50 Hz + reads   : {e:7.2f} us/substep  ({1e6 / e:8.0f} substeps/s)  "
        f"ratio {e / b:.2f}; {e * 20 / 1e3:.2f} ms per 50 Hz control step"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
