"""Cost of generating the scenario bank: CPU per accepted layout per level, compiled and numpy.

Usage: ``.venv/bin/python benchmarks/bench_bank_generation.py [--no-numpy] [N_SEEDS] [LEVEL ...]``
(default 10 train seeds 0 … N−1 of each level 1 2 3). Every seed is generated as the bank's
generator does (``generate_layout(make_generator(), level, seed)``), once with the compiled
kernels (``ucpr_gym.masts.clearance_kernel``, ``route_kernel``; numba) and, unless
``--no-numpy``, once with their numpy code (side by side in this process, after a warm-up);
both must yield the same layouts (checked). Prints, per level and path, the CPU seconds per
accepted layout (rejections included), the planner and geometric rejections, the median CPU
of building the route planner of an accepted layout, and the ratio.
CPU time (``time.process_time``) is this process's, so a loaded machine changes it little.
"""

from __future__ import annotations

import sys
import time

import numpy as np

from ucpr_gym.masts import clearance_kernel, route_kernel
from ucpr_gym.masts.scenario_bank import LEVELS, decode_obstacles, generate_layout, make_generator


def run(level: int, seeds: range, compiled: bool) -> tuple[float, list, object, float]:
    """CPU seconds, the rows and the generator's counts of ``seeds`` at ``level``, and the
    median CPU seconds of building the planner of an accepted layout."""
    available = clearance_kernel.AVAILABLE, route_kernel.AVAILABLE
    clearance_kernel.AVAILABLE = route_kernel.AVAILABLE = compiled and all(available)
    try:
        gen = make_generator()
        generate_layout(gen, 1, 10**6 + 999)  # warm-up: kernels, tension grids
        gen.stats = type(gen.stats)()
        t0 = time.process_time()
        rows = [generate_layout(gen, level, s) for s in seeds]
        cpu = time.process_time() - t0
        builds = []
        for r in rows:
            if r is not None:
                c0 = time.process_time()
                gen.planner(decode_obstacles(r["obstacles"][:level]))
                builds.append(time.process_time() - c0)
        return cpu, rows, gen.stats, float(np.median(builds)) if builds else float("nan")
    finally:
        clearance_kernel.AVAILABLE, route_kernel.AVAILABLE = available


def same(a: list, b: list) -> bool:
    return all(
        (x is None and y is None)
        or (
            x is not None
            and y is not None
            and all(np.asarray(x[k]).tobytes() == np.asarray(y[k]).tobytes() for k in x)
        )
        for x, y in zip(a, b, strict=True)
    )


def main(argv: list[str] | None = None) -> None:
    args = sys.argv[1:] if argv is None else argv
    numpy_too = "--no-numpy" not in args
    args = [a for a in args if a != "--no-numpy"]
    n = int(args[0]) if args else 10
    levels = [int(a) for a in args[1:]] or list(LEVELS)
    print(f"compiled kernels available: {clearance_kernel.AVAILABLE and route_kernel.AVAILABLE}")
    print(
        "| level | path | seeds | accepted | CPU s per accepted | planner rej. | geometric rej. "
        "| planner build CPU s |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for level in levels:
        seeds = range(n)
        results = {}
        for name, compiled in (("compiled", True), ("numpy", False))[: 2 if numpy_too else 1]:
            cpu, rows, st, build = run(level, seeds, compiled)
            results[name] = cpu, rows
            ok = sum(r is not None for r in rows)
            print(
                f"| {level} | {name} | {n} | {ok} | {cpu / max(ok, 1):.2f} | "
                f"{st.planner_rejections} | {st.geometric_rejections} | {build:.3f} |",
                flush=True,
            )
        if numpy_too:
            (fast, a), (slow, b) = results["compiled"], results["numpy"]
            print(f"level {level}: numpy / compiled {slow / fast:.1f}x, same layouts {same(a, b)}")


if __name__ == "__main__":
    main()
