"""A bank of verified mast-task layouts with disjoint train, test and validation splits
(``UCPR-Masts-v1``).

Generating a layout costs a planner rollout (about a second), so ``UCPR-Masts-v1`` draws its
layouts from a bank generated once (``python scripts/make_scenario_bank.py``) and shipped as
package data (``ucpr_gym/data/scenarios_v1.npz``). Layout ``j`` of level ``n`` (obstacles per
layout) and split ``s`` comes from the seed ``SPLIT_SEEDS[s] + j`` (``numpy`` generator seeded
with ``(n, seed)``), so the train, test and validation seed ranges are disjoint, as Procgen
separates levels. Train is for learning, validation for choosing (``ucpr tune`` scores its
trials there), test for reporting (``ucpr evaluate``). Each seed runs
:class:`~ucpr_gym.masts.scenarios.ScenarioGenerator` with
:class:`~ucpr_gym.masts.route.MastRoutePlanner` as the verifying planner; a seed whose
``max_tries`` layouts are all rejected is recorded as failed (no layout).

The file (``numpy.savez_compressed``) holds, per layout: ``level`` (obstacles), ``split`` (the
split's position in ``SPLIT_SEEDS``: 0 train, 1 test, 2 validation), ``seed``, ``obstacles``
(L, 3, 9) float32 rows ``[kind, cx, cy, cz, a, b, c, yaw, 0]`` (kind 0 none, 1 box with half
extents a, b, c, 2 cylinder with radius a and height b, 3 sphere of radius a), ``margins``
(L, 3) float32: nominal min clearance, planned min clearance (m), planned min tension (N),
``plan`` (L, D, 6) float32: the mast configuration at every decision time of the planner's
verifying rollout, and ``meta``: a JSON string with the format version, the package version,
the generator parameters, the reference it was made for, the seed ranges and the per-level
statistics (accepted, rejected, failed seeds, seconds). The obstacle parameters are rounded to
float32 *before* verification, so a stored layout is exactly the verified one. Version 2 added
the validation split; a version-1 bank (train and test only) still loads."""

from __future__ import annotations

import json
import os
import tempfile
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ucpr_gym.config_io import short_repr, truncate
from ucpr_gym.control.feedforward import FeedforwardExecutor
from ucpr_gym.geometry import Box, Cylinder, Obstacle, Sphere
from ucpr_gym.masts.planner import plan_rollout
from ucpr_gym.masts.route import MastRoutePlanner
from ucpr_gym.masts.scenarios import ScenarioGenerator
from ucpr_gym.params import default_robot
from ucpr_gym.planning.paths.reference import Reference
from ucpr_gym.planning.paths.segments import load_path_arg
from ucpr_gym.settings import SimParams

__all__ = [
    "BANK_VERSION",
    "READABLE_VERSIONS",
    "DEFAULT_BANK_PATH",
    "LEVELS",
    "REGENERATE",
    "SPLIT_PURPOSES",
    "SPLIT_SEEDS",
    "ScenarioBank",
    "REFERENCE",
    "decode_obstacles",
    "encode_obstacles",
    "make_generator",
    "reference_samples",
]

#: Format version of the bank file (a change of layout or semantics bumps it).
BANK_VERSION = 2
#: The versions :meth:`ScenarioBank.load` reads (1: no validation split).
READABLE_VERSIONS = (1, 2)
#: Obstacles per layout of the bank's levels.
LEVELS = (1, 2, 3)
#: First seed of each split (layout j of a split uses seed ``SPLIT_SEEDS[split] + j``).
SPLIT_SEEDS = {"train": 0, "test": 1_000_000, "validation": 2_000_000}
#: What each split is for (the words the refusals quote).
SPLIT_PURPOSES = {
    "train": "learning",
    "test": "reporting (ucpr evaluate)",
    "validation": "choosing among trained policies (ucpr tune scores its trials there)",
}
MAX_OBSTACLES = max(LEVELS)
DEFAULT_BANK_PATH = Path(__file__).resolve().parents[1] / "data" / "scenarios_v1.npz"
#: How to rebuild the bank (quoted in every error about a missing or corrupt file).
REGENERATE = "python scripts/make_scenario_bank.py --out {path}"
_KEYS = ("level", "split", "seed", "obstacles", "margins", "plan", "meta")
_KIND = {Box: 1, Cylinder: 2, Sphere: 3}
_SPLIT_CODES = ", ".join(f"{j} ({s})" for j, s in enumerate(SPLIT_SEEDS))


def encode_obstacles(obstacles: Sequence[Obstacle], rows: int = MAX_OBSTACLES) -> np.ndarray:
    """(rows, 9) float32 rows of ``obstacles`` (module docstring), zero rows for missing."""
    out = np.zeros((rows, 9), dtype=np.float32)
    for j, o in enumerate(obstacles):
        if isinstance(o, Box):
            out[j] = [1, *o.center_m, *o.half_extents_m, o.yaw_rad, 0]
        elif isinstance(o, Cylinder):
            out[j] = [2, *o.center_m, o.radius_m, o.height_m, 0, 0, 0]
        else:
            out[j] = [3, *o.center_m, o.radius_m, 0, 0, 0, 0]
    return out


def decode_obstacles(rows: np.ndarray) -> tuple[Obstacle, ...]:
    """The obstacles of (k, 9) rows written by :func:`encode_obstacles`."""
    out: list[Obstacle] = []
    for r in np.asarray(rows, dtype=float):
        kind, c = int(r[0]), (r[1], r[2], r[3])
        if kind == 1:
            out.append(Box(c, (r[4], r[5], r[6]), float(r[7])))
        elif kind == 2:
            out.append(Cylinder(c, float(r[4]), float(r[5])))
        elif kind == 3:
            out.append(Sphere(c, float(r[4])))
    return tuple(out)


def quantised(obstacles: Sequence[Obstacle]) -> tuple[Obstacle, ...]:
    """``obstacles`` with every parameter rounded to float32 (what the bank stores)."""
    return decode_obstacles(encode_obstacles(obstacles, len(obstacles)))


def _shape_problem(arrays: dict[str, np.ndarray]) -> str | None:
    """What is wrong with the arrays' shapes and dtypes (None: nothing)."""
    n = len(arrays["level"]) if arrays["level"].ndim == 1 else -1
    expected = {
        "level": (n,),
        "split": (n,),
        "seed": (n,),
        "obstacles": (n, MAX_OBSTACLES, 9),
        "margins": (n, 3),
        "plan": (n, arrays["plan"].shape[1] if arrays["plan"].ndim == 3 else -1, 6),
    }
    for key, shape in expected.items():
        a = arrays[key]
        if a.shape != shape or -1 in shape:
            want = "(L,)" if len(shape) == 1 else f"(L, {', '.join(map(str, shape[1:]))})"
            return f"array {key!r} has shape {a.shape}, expected {want.replace('-1', 'D')}"
        numeric = np.issubdtype(a.dtype, np.integer if len(shape) == 1 else np.floating)
        if not numeric:
            return f"array {key!r} has dtype {a.dtype}, expected numbers"
    return None


def _entry_problem(arrays: dict[str, np.ndarray]) -> str | None:
    """The first layout (entry) whose values are not those of a verified layout: a level not in
    LEVELS, a split other than 0/1/2, an obstacle kind other than 0-3, as many obstacles as its
    level, NaN/inf in its obstacles, margins or plan, a size <= 0 (None: every entry is good)."""
    obstacles, kind = arrays["obstacles"], arrays["obstacles"][:, :, 0]
    known = np.isin(kind, list(_KIND.values()) + [0])
    sizes = obstacles[:, :, 4:7]
    size_bad = (
        ((kind == 1)[..., None] & (sizes <= 0)).any(-1)
        | ((kind == 2)[..., None] & (sizes[..., :2] <= 0)).any(-1)
        | ((kind == 3) & (sizes[..., 0] <= 0))
    )
    checks = (
        (~np.isin(arrays["level"], LEVELS), f"level not in {list(LEVELS)}"),
        (~np.isin(arrays["split"], range(len(SPLIT_SEEDS))), f"split not one of {_SPLIT_CODES}"),
        (~np.all(np.isfinite(obstacles), axis=(1, 2)), "non-finite obstacle parameters"),
        (~known.all(axis=1), "unknown obstacle kind (valid: 0 none, 1 box, 2 cylinder, 3 sphere)"),
        ((kind != 0).sum(axis=1) != arrays["level"], "obstacle count differs from its level"),
        (size_bad.any(axis=1), "an obstacle size <= 0"),
        (~np.all(np.isfinite(arrays["margins"]), axis=1), "non-finite margins"),
        (~np.all(np.isfinite(arrays["plan"]), axis=(1, 2)), "non-finite plan"),
    )
    for bad, what in checks:
        if bad.any():
            j = int(np.flatnonzero(bad)[0])
            return f"layout {j}: {what} ({int(bad.sum())} layouts)"
    return None


@dataclass(frozen=True)
class ScenarioBank:
    """The loaded bank: per-layout arrays (module docstring) and the metadata."""

    level: np.ndarray
    split: np.ndarray
    seed: np.ndarray
    obstacles: np.ndarray
    margins: np.ndarray
    plan: np.ndarray
    meta: dict[str, Any]
    path: str = "<memory>"

    @classmethod
    def load(cls, path: str | os.PathLike | None = None) -> ScenarioBank:
        """Read and check a bank file; ``ValueError`` naming it (and how to regenerate it)
        if it is missing, unreadable, of another version or inconsistent."""
        p = Path(DEFAULT_BANK_PATH if path is None else path)
        how = REGENERATE.format(path=p)
        if p.is_dir():
            raise ValueError(f"scenario bank {p} is a directory, not a bank file (.npz)")
        if not p.is_file():
            raise ValueError(f"scenario bank {p} does not exist; generate it with `{how}`")
        try:
            with np.load(p, allow_pickle=False) as z:
                missing = [k for k in _KEYS if k not in z.files]
                if missing:
                    raise ValueError(f"missing arrays {missing}")
                arrays = {k: z[k] for k in _KEYS}
            meta = json.loads(str(arrays.pop("meta")))
            if not isinstance(meta, dict):
                raise ValueError("meta is not a JSON object")
        except Exception as exc:  # noqa: BLE001 - any read error means a corrupt file
            raise ValueError(
                f"scenario bank {p} is corrupt ({truncate(str(exc), 120)}); regenerate it "
                f"with `{how}`"
            ) from None
        if meta.get("version") not in READABLE_VERSIONS:
            raise ValueError(
                f"scenario bank {p} is corrupt or of version {short_repr(meta.get('version'))} "
                f"(expected {' or '.join(map(str, READABLE_VERSIONS))}); regenerate it with `{how}`"
            )
        problem = _shape_problem(arrays) or _entry_problem(arrays)
        if problem:
            raise ValueError(f"scenario bank {p} is corrupt: {problem}; regenerate it with `{how}`")
        return cls(**arrays, meta=meta, path=str(p))

    def indices(self, levels: Sequence[int], split: str) -> np.ndarray:
        """Layout indices of ``split`` (a key of ``SPLIT_SEEDS``) with a level in ``levels``."""
        if split not in SPLIT_SEEDS:
            raise ValueError(f"split must be one of {sorted(SPLIT_SEEDS)}, got {split!r}")
        s = list(SPLIT_SEEDS).index(split)
        idx = np.flatnonzero(np.isin(self.level, list(levels)) & (self.split == s))
        if idx.size == 0:
            raise ValueError(
                f"scenario bank {self.path} has no {split} layouts with {list(levels)} "
                f"obstacles; regenerate it with `{REGENERATE.format(path=self.path)}`"
            )
        return idx

    def layout(self, index: int) -> tuple[Obstacle, ...]:
        """The obstacles of layout ``index``."""
        return decode_obstacles(self.obstacles[index])

    def counts(self) -> dict[str, dict[int, int]]:
        """Layouts per split and level."""
        return {
            s: {n: int(np.sum((self.level == n) & (self.split == j))) for n in LEVELS}
            for j, s in enumerate(SPLIT_SEEDS)
        }


def save_bank(path: str | os.PathLike, rows: list[dict[str, Any]], meta: dict[str, Any]) -> None:
    """Write ``rows`` (one dict per layout) atomically (a temporary file, then a rename)."""
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    n_dec = max((len(r["plan"]) for r in rows), default=0)
    plan = np.zeros((len(rows), n_dec, 6), dtype=np.float32)
    for j, r in enumerate(rows):
        plan[j, : len(r["plan"])] = r["plan"]
    arrays = {
        "level": np.array([r["level"] for r in rows], dtype=np.int8),
        "split": np.array([r["split"] for r in rows], dtype=np.int8),
        "seed": np.array([r["seed"] for r in rows], dtype=np.int64),
        "obstacles": np.array([r["obstacles"] for r in rows], dtype=np.float32).reshape(
            -1, MAX_OBSTACLES, 9
        ),
        "margins": np.array([r["margins"] for r in rows], dtype=np.float32).reshape(-1, 3),
        "plan": plan,
        "meta": np.array(json.dumps(meta)),
    }
    fd, tmp = tempfile.mkstemp(dir=p.parent, suffix=".npz")
    os.close(fd)
    try:
        np.savez_compressed(tmp, **arrays)
        os.chmod(tmp, 0o644)  # mkstemp makes it private; package data is world-readable
        os.replace(tmp, p)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def generate_layout(generator: Any, level: int, seed: int) -> dict[str, Any] | None:
    """One verified layout of ``level`` obstacles from ``seed`` (None if every try failed)."""
    rng = np.random.default_rng((level, seed))
    generator.n_obstacles = (level, level)
    try:
        sc = generator.sample(rng)
    except RuntimeError:
        return None
    steps = max(1, int(round(generator.replan_s / generator.dt_s)))
    masts = (
        sc.masts if sc.masts is not None else plan_rollout(generator.planner(sc.obstacles), steps)
    )
    return {
        "level": level,
        "seed": seed,
        "obstacles": encode_obstacles(sc.obstacles),
        "margins": [
            sc.nominal_min_clearance_m,
            sc.planned_min_clearance_m,
            sc.planned_min_tension_n,
        ],
        "plan": masts[::steps].astype(np.float32),
    }


def timed(fn: Any, *args: Any) -> tuple[Any, float]:
    """``fn(*args)`` and its wall time in seconds."""
    t0 = time.perf_counter()
    out = fn(*args)
    return out, time.perf_counter() - t0


#: The reference the bank is made for (UCPR-Masts-v1's defaults).
REFERENCE = {"path": "paper", "planner": "quintic", "speed": 4.0, "control_hz": 50}


def reference_samples(speed: float, control_hz: int, path: str, planner: str):
    """Reference positions and accelerations (N, 3) every control period, as the env has."""
    reference = Reference(load_path_arg(path), planner, speed)
    dt = 1.0 / control_hz
    n = round(reference.duration_s / dt)
    times = np.minimum(np.arange(n + 1) * dt, reference.duration_s)
    plan = FeedforwardExecutor(default_robot(), reference).plan(times)
    return plan.p_m, reference.sample(times)[2], dt


#: What a bank layout's verifying rollout must keep (nominal model): every tension
#: T_min + this (the randomised robot in the PyBullet env went slack on plans that kept
#: 3.5 N or less and kept every one that kept 3.6 N or more: docs/results/history.md,
#: UCPR-Masts-v1), and this cable clearance.
ACCEPT_TENSION_MARGIN_N = 3.5
ACCEPT_CLEARANCE_M = 0.015


def make_generator(**overrides: Any) -> ScenarioGenerator:
    """The generator the bank is made with (the reference of ``REFERENCE``); ``overrides``
    replace its fields."""
    p_m, acc, dt = reference_samples(**REFERENCE)
    robot, actuators = default_robot(), SimParams().actuators
    kwargs = dict(
        n_obstacles=(1, 1),
        planner_kwargs={"actuators": actuators},
        planner_cls=MastRoutePlanner,
        quantise=quantised,
        max_tries=60,
        accept_clearance_m=ACCEPT_CLEARANCE_M,
        tension_margin_n=ACCEPT_TENSION_MARGIN_N,
        clearance_cap_m=0.1,
    )
    return ScenarioGenerator(robot, p_m, acc, dt, **(kwargs | overrides))


def merge_banks(out: str | os.PathLike, paths: Sequence[str | os.PathLike]) -> ScenarioBank:
    """Write one bank with the layouts of banks of disjoint levels (e.g. generated in
    parallel); the metadata keeps every part's seed ranges and statistics."""
    banks = [ScenarioBank.load(p) for p in paths]
    levels = [set(np.unique(b.level).tolist()) for b in banks]
    if any(a & b for i, a in enumerate(levels) for b in levels[i + 1 :]):
        raise ValueError(
            f"banks {list(map(str, paths))} share levels {levels}; merge disjoint ones"
        )
    rows = [
        {
            "level": int(b.level[j]),
            "split": int(b.split[j]),
            "seed": int(b.seed[j]),
            "obstacles": b.obstacles[j],
            "margins": b.margins[j],
            "plan": b.plan[j],
        }
        for b in banks
        for j in range(len(b.level))
    ]
    meta = dict(banks[0].meta)
    for key in ("seed_ranges", "stats"):
        meta[key] = {k: v for b in banks for k, v in b.meta[key].items()}
    meta["wall_s"] = max(b.meta["wall_s"] for b in banks)
    save_bank(out, rows, meta)
    return ScenarioBank.load(out)
