"""UCPR-Masts-v1 on the test split: fixed masts vs the mast planners, per level; reset cost.

Usage: ``.venv/bin/python benchmarks/bench_masts_v1.py [--route-only] [--speed-only]
[--bank FILE] [--verbose] [N_LAYOUTS] [LEVEL ...]`` (default 100 test layouts of each level
1 2 3, or as many as the bank has; episode j runs with seed j). ``--route-only`` evaluates
only the whole-loop planner and skips the reset/speed figures, ``--speed-only`` prints only
those, ``--bank`` reads a bank file other than the packaged one, ``--verbose`` prints a line
per episode. Every failed episode of the route planner is listed (bank index, collisions,
slack steps, end step, the bank's planned margins): the classification behind the bank's
acceptance margins. Prints, per level and policy, collision-free %, whole loops %, success %,
min clearance, slack steps, ripple, mast travel, compute per decision (and the route planner's
per-layout setup), then the median reset time of v1 against v0 and the control steps/s of
both with fixed masts (measured side by side).
"""

from __future__ import annotations

import os
import sys
import time

import gymnasium as gym
import numpy as np

import ucpr_gym  # noqa: F401 - registers the ids
from ucpr_gym.baselines import FixedMasts, MastPlannerPolicy
from ucpr_gym.evaluation.loop import run_episode
from ucpr_gym.masts.route import MastRoutePlanner
from ucpr_gym.masts.scenario_bank import ScenarioBank

_DIFFICULTY = {1: "easy", 2: "medium", 3: "hard"}


def _row(name: str, eps: list, times_ms: list[float], setup_s: list[float]) -> str:
    col = np.array([e.collisions == 0 for e in eps])
    loops = np.array([not e.terminated for e in eps])
    succ = np.array([e.success for e in eps])
    dec = f"{np.median(times_ms):.2f} ms" if times_ms else "0"
    setup = f"{np.median(setup_s):.2f} s" if setup_s else "-"
    return (
        f"| {name} | {len(eps)} | {100 * col.mean():.0f} | {100 * loops.mean():.0f} | "
        f"{100 * succ.mean():.0f} | {1e3 * min(e.min_clearance_m for e in eps):.1f} | "
        f"{np.mean([e.slack_events for e in eps]):.1f} | "
        f"{np.mean([e.tension_ripple_n_s for e in eps]):.0f} | "
        f"{np.mean([e.mast_travel for e in eps]):.2f} | {dec} | {setup} |"
    )


def evaluate_level(
    level: int, n: int, route_only: bool = False, bank: str | None = None, verbose: bool = False
) -> None:
    env = gym.make("UCPR-Masts-v1", split="test", difficulty=_DIFFICULTY[level], bank=bank)
    pool = env.unwrapped._pool[:n]
    policies = [
        FixedMasts(),
        MastPlannerPolicy(env, name="mast_planner (v0 search)"),
        MastPlannerPolicy(env, name="mast_route (DP)", planner_cls=MastRoutePlanner),
    ][2 if route_only else 0 :]
    print(f"\n{level} obstacle(s), {len(pool)} test layouts")
    print(
        "| policy | n | collision-free % | whole loops % | success % | min clearance mm | "
        "slack steps | ripple N/s | mast travel | per decision | setup |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for pol in policies:
        eps = []
        for j, idx in enumerate(pool):
            eps.append(run_episode(env, pol, seed=j, options={"bank_index": int(idx)}))
            if verbose:
                e = eps[-1]
                print(
                    f"  {pol.name} seed {j} bank index {idx}: success {e.success}, collisions "
                    f"{e.collisions}, slack steps {e.slack_events}, steps {e.steps}",
                    flush=True,
                )
        times = [1e3 * t for t in getattr(pol, "decision_times_s", [])]
        print(_row(pol.name, eps, times, getattr(pol, "setup_times_s", [])), flush=True)
        if getattr(pol, "planner_cls", None) is MastRoutePlanner:
            margins = env.unwrapped.bank.margins
            for idx, e in zip(pool, eps, strict=True):
                if not e.success:
                    print(
                        f"  failed: bank index {idx}, collisions {e.collisions}, slack steps "
                        f"{e.slack_events}, terminated {e.terminated}, steps {e.steps}, planned "
                        f"clearance {1e3 * margins[idx, 1]:.1f} mm, planned min tension "
                        f"{margins[idx, 2]:.2f} N",
                        flush=True,
                    )
    env.close()


def reset_and_speed(rounds: int = 5, steps: int = 1000) -> None:
    """Median reset time of v1 and v0, and control steps per second with fixed masts of
    both, measured side by side: ``rounds`` alternating rounds of ``steps`` control steps
    each (episodes from seeds 0, 1, ...), CPU time of this process and wall time (quote the
    load average printed with them on a shared machine)."""
    v0 = gym.make("UCPR-Masts-v0").unwrapped
    v1 = gym.make("UCPR-Masts-v1").unwrapped
    print(f"load average before: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    # wall time and this process's CPU time (on a shared machine the CPU time is the cost)
    for name, env, n_seeds in (("v0", v0, 5), ("v1", v1, 50)):
        wall, cpu = [], []
        for s in range(n_seeds):
            t0, c0 = time.perf_counter(), time.process_time()
            env.reset(seed=s)
            wall.append(time.perf_counter() - t0)
            cpu.append(time.process_time() - c0)
        print(
            f"reset {name}: median {1e3 * np.median(wall):.1f} ms wall, "
            f"{1e3 * np.median(cpu):.1f} ms CPU over {n_seeds} seeds"
        )
    zero = np.zeros(6, dtype=np.float32)
    rates = {k: {"wall": [], "cpu": []} for k in ("v0", "v1")}
    seeds = {"v0": 0, "v1": 0}
    for _ in range(rounds):  # alternate the two envs so that they share the machine's load
        for name, env in (("v0", v0), ("v1", v1)):
            env.reset(seed=seeds[name])
            n, wall, cpu = 0, 0.0, 0.0
            while n < steps:
                t0, c0 = time.perf_counter(), time.process_time()
                _, _, term, trunc, info = env.step(zero)
                wall += time.perf_counter() - t0
                cpu += time.process_time() - c0
                n += info.get("control_steps", 1)
                if term or trunc:  # resets are timed above, not here
                    seeds[name] += 1
                    env.reset(seed=seeds[name])
            rates[name]["wall"].append(n / wall)
            rates[name]["cpu"].append(n / cpu)
    for clock in ("wall", "cpu"):
        med = {k: float(np.median(v[clock])) for k, v in rates.items()}
        print(
            f"fixed masts, control steps per {clock} second (median of {rounds} rounds of "
            f"{steps}): v0 {med['v0']:.0f}, v1 {med['v1']:.0f}, ratio {med['v1'] / med['v0']:.2f}"
        )
    print(f"load average after: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    v0.close()
    v1.close()


def main(argv: list[str] | None = None) -> None:
    args = sys.argv[1:] if argv is None else argv
    route_only, speed_only = "--route-only" in args, "--speed-only" in args
    verbose = "--verbose" in args
    bank = None
    if "--bank" in args:
        i = args.index("--bank")
        bank, args = args[i + 1], args[:i] + args[i + 2 :]
    args = [a for a in args if a not in ("--route-only", "--speed-only", "--verbose")]
    n = int(args[0]) if args else 100
    levels = [int(a) for a in args[1:]] or [1, 2, 3]
    if speed_only:
        reset_and_speed()
        return
    bank_meta = ScenarioBank.load(bank).meta
    for lv, st in bank_meta["stats"].items():
        print(
            f"bank level {lv}: accepted {st['accepted']}, planner rejection rate "
            f"{st['planner_rejection_rate']:.3f}, failed seeds {st['failed_seeds']}, "
            f"{st['seconds']:.0f} s"
        )
    for lv in levels:
        try:
            evaluate_level(lv, n, route_only, bank, verbose)
        except ValueError as exc:  # a level the bank has no test layouts of
            print(f"\n{lv} obstacle(s): {exc}")
    if not route_only:
        reset_and_speed()


if __name__ == "__main__":
    main()
