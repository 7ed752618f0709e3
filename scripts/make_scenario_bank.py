"""Generate the ``UCPR-Masts-v1`` scenario bank (verified layouts, train/test/validation splits).

Usage::

    python scripts/make_scenario_bank.py [--out ucpr_gym/data/scenarios_v1.npz]
        [--train 2000] [--test 200] [--validation 200] [--levels 1 2 3] [--block 50]
    python scripts/make_scenario_bank.py --out BANK --merge PART1 PART2 ...
    python scripts/make_scenario_bank.py --out PART --levels 3 --resume   # continue PART
    python scripts/make_scenario_bank.py --resume   # add a split's layouts, e.g. a new split

Levels can be generated in parallel processes (``--levels 1 2`` and ``--levels 3`` into two
files) and merged with ``--merge``.

Layouts are generated in blocks (``--block`` train and proportionally many test and validation
layouts per level, round robin over the levels); the bank is rewritten (atomically) after every
block, so an interrupted run leaves a valid, smaller bank with the same proportions
(``--test-first``: the whole test split first, then the blocks). ``--resume`` continues the
bank at ``--out`` where it stopped (its seed ranges and statistics; a split it has no seed range
for starts at its first seed). Layouts depend only on their seed, so a resumed bank equals an
uninterrupted one, and the bank's existing rows are kept as they are, first: resuming a bank
with a larger count of one split appends that split's new layouts after them. The per-level
acceptance statistics (planner rejection rate) and the generation time are stored in the bank's
metadata and printed. See :mod:`ucpr_gym.masts.scenario_bank` for the format."""

from __future__ import annotations

import argparse
import dataclasses
import subprocess
import time
from pathlib import Path

import ucpr_gym
from ucpr_gym.masts.scenario_bank import (
    BANK_VERSION,
    DEFAULT_BANK_PATH,
    REFERENCE,
    SPLIT_SEEDS,
    ScenarioBank,
    generate_layout,
    make_generator,
    merge_banks,
    save_bank,
)


def _code_version() -> str:
    try:
        rev = subprocess.run(
            ["git", "rev-parse", "--short", "HEAD"],
            capture_output=True,
            text=True,
            check=False,
            cwd=Path(__file__).resolve().parent,
        ).stdout.strip()
    except OSError:
        rev = ""
    return f"{ucpr_gym.__version__}+{rev}" if rev else ucpr_gym.__version__


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "--out", default=str(DEFAULT_BANK_PATH), help="bank file (default: %(default)s)"
    )
    ap.add_argument("--train", type=int, default=2000, help="train layouts per level")
    ap.add_argument("--test", type=int, default=200, help="test layouts per level")
    ap.add_argument("--validation", type=int, default=200, help="validation layouts per level")
    ap.add_argument("--levels", type=int, nargs="+", default=[1, 2, 3], help="obstacle counts")
    ap.add_argument("--block", type=int, default=50, help="train layouts per level and block")
    ap.add_argument(
        "--merge", nargs="+", metavar="BANK", help="merge banks of disjoint levels into --out"
    )
    ap.add_argument("--test-first", action="store_true", help="generate the whole test split first")
    ap.add_argument("--resume", action="store_true", help="continue the bank at --out")
    args = ap.parse_args(argv)
    if args.merge:
        print(merge_banks(args.out, args.merge).counts())
        return
    wanted = {"train": args.train, "test": args.test, "validation": args.validation}
    if min(wanted.values()) < 0 or args.block < 1:
        raise SystemExit("--train/--test/--validation must be >= 0 and --block >= 1")
    gen = make_generator()
    stats = {
        n: {
            "accepted": 0,
            "planner_rejections": 0,
            "geometric_rejections": 0,
            "failed_seeds": 0,
            "seconds": 0.0,
        }
        for n in args.levels
    }
    rows: list[dict] = []
    next_seed = {(n, s): SPLIT_SEEDS[s] for n in args.levels for s in SPLIT_SEEDS}
    wall_before = 0.0
    if args.resume:
        rows, wall_before = _resume(args.out, args.levels, stats, next_seed)
    fields = {
        f.name: getattr(gen, f.name)
        for f in dataclasses.fields(gen)
        if f.name
        in (
            "lead_s",
            "replan_s",
            "accept_clearance_m",
            "tension_margin_n",
            "clearance_cap_m",
            "ee_margin_m",
            "start_clearance_m",
            "max_tries",
        )
    }
    t_start = time.time()

    def run(level: int, split: str, count: int) -> None:
        for _ in range(count):
            seed = next_seed[(level, split)]
            next_seed[(level, split)] += 1
            before = dataclasses.replace(gen.stats)
            t0 = time.perf_counter()
            row = generate_layout(gen, level, seed)
            st = stats[level]
            st["seconds"] += time.perf_counter() - t0
            st["accepted"] += gen.stats.accepted - before.accepted
            st["planner_rejections"] += gen.stats.planner_rejections - before.planner_rejections
            st["geometric_rejections"] += (
                gen.stats.geometric_rejections - before.geometric_rejections
            )
            if row is None:
                st["failed_seeds"] += 1
                continue
            row["split"] = list(SPLIT_SEEDS).index(split)
            rows.append(row)

    def write() -> None:
        for st in stats.values():
            n = st["accepted"] + st["planner_rejections"]
            st["planner_rejection_rate"] = st["planner_rejections"] / n if n else 0.0
        meta = {
            "version": BANK_VERSION,
            "code_version": _code_version(),
            "generator": {
                "planner": "MastRoutePlanner",
                **fields,
                "planner_kwargs": {
                    k: (dataclasses.asdict(v) if dataclasses.is_dataclass(v) else v)
                    for k, v in gen.planner_kwargs.items()
                },
            },
            "reference": REFERENCE,
            "seed_ranges": {
                f"{s}_{n}": [SPLIT_SEEDS[s], next_seed[(n, s)]]
                for n in args.levels
                for s in SPLIT_SEEDS
            },
            "stats": {str(n): st for n, st in stats.items()},
            "wall_s": wall_before + time.time() - t_start,
        }
        save_bank(args.out, rows, meta)
        counts = {
            s: {n: sum(1 for r in rows if r["level"] == n and r["split"] == j) for n in args.levels}
            for j, s in enumerate(SPLIT_SEEDS)
        }
        rates = {n: round(st["planner_rejection_rate"], 3) for n, st in stats.items()}
        print(
            f"{time.time() - t_start:7.0f} s  {counts}  planner rejection rate {rates}",
            flush=True,
        )

    done = {
        s: {n: sum(1 for r in rows if r["level"] == n and r["split"] == j) for n in args.levels}
        for j, s in enumerate(SPLIT_SEEDS)
    }
    if args.test_first:
        for n in args.levels:
            while done["test"][n] < args.test:
                chunk = min(args.block, args.test - done["test"][n])
                run(n, "test", chunk)
                done["test"][n] += chunk
                write()
    left = {(n, s): max(0, wanted[s] - done[s][n]) for n in args.levels for s in SPLIT_SEEDS}
    sizes = {s: max(1, round(args.block * wanted[s] / max(args.train, 1))) for s in SPLIT_SEEDS}
    while any(left.values()):
        for n in args.levels:
            for s in ("test", "validation", "train"):
                size = sizes[s]
                chunk = min(size, left[(n, s)])
                run(n, s, chunk)
                left[(n, s)] -= chunk
        write()


def _resume(out: str, levels: list[int], stats: dict, next_seed: dict) -> tuple[list, float]:
    """The rows of the bank at ``out`` and its wall time; ``stats`` and ``next_seed`` are
    updated from its metadata (its levels must be ``levels``)."""
    bank = ScenarioBank.load(out)
    have = sorted(int(n) for n in bank.meta["stats"])
    if have != sorted(levels):
        raise SystemExit(f"--resume: {out} has levels {have}, not --levels {sorted(levels)}")
    for n in levels:
        stats[n].update(bank.meta["stats"][str(n)])
        for s in SPLIT_SEEDS:
            first = [SPLIT_SEEDS[s], SPLIT_SEEDS[s]]
            next_seed[(n, s)] = bank.meta["seed_ranges"].get(f"{s}_{n}", first)[1]
    rows = [
        {
            "level": int(bank.level[j]),
            "split": int(bank.split[j]),
            "seed": int(bank.seed[j]),
            "obstacles": bank.obstacles[j],
            "margins": bank.margins[j],
            "plan": bank.plan[j],
        }
        for j in range(len(bank.level))
    ]
    return rows, float(bank.meta.get("wall_s", 0.0))


if __name__ == "__main__":
    main()
