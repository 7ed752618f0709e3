"""Seeded random closed line/arc loops inside the tension-feasible workspace.

Each loop starts and ends at the same point, has ``n_segments`` lines and arcs between random
vertices, and runs at a nominal path speed like the paper's (10 mm/s). A loop is accepted only
if every planner's reference keeps every cable tension at least ``margin_n`` inside
[T_min, T_max] at the requested ``speed`` (inverse dynamics, masts nominal), so any planner can
be run on it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ucpr_gym.checks import check_positive
from ucpr_gym.model.dynamics import solve_tensions
from ucpr_gym.model.kinematics import make_q
from ucpr_gym.params import RobotParams
from ucpr_gym.planning.paths.reference import METHODS, Reference
from ucpr_gym.planning.paths.segments import ArcSegment, LineSegment, PiecewisePath

__all__ = ["RandomPathSpec", "random_path"]


@dataclass(frozen=True)
class RandomPathSpec:
    """Where and how random loops are drawn (SI units).

    Attributes:
        center_m: centre of the sampling cylinder (the paper loop's centre by default).
        radius_m: horizontal radius of the cylinder the vertices are drawn in.
        z_range_m: height range of the vertices.
        n_segments: (min, max) number of segments.
        arc_probability: chance that a segment is an arc rather than a line.
        path_speed_m_s: nominal speed along the path (segment time = length / speed).
        min_segment_m: shortest allowed segment chord.
        margin_n: required tension margin to [T_min, T_max] at every sample.
    """

    center_m: tuple[float, float, float] = (0.0, -0.03, 0.25)
    radius_m: float = 0.12
    z_range_m: tuple[float, float] = (0.18, 0.32)
    n_segments: tuple[int, int] = (3, 6)
    arc_probability: float = 0.4
    path_speed_m_s: float = 0.01
    min_segment_m: float = 0.03
    margin_n: float = 2.0

    def __post_init__(self) -> None:
        check_positive("radius_m", self.radius_m)
        check_positive("path_speed_m_s", self.path_speed_m_s)
        check_positive("min_segment_m", self.min_segment_m)
        lo, hi = self.n_segments
        if not (isinstance(lo, int) and isinstance(hi, int) and 2 <= lo <= hi):
            raise ValueError(f"n_segments must be integers 2 <= min <= max, got {self.n_segments}")
        if not 0.0 <= self.arc_probability <= 1.0:
            raise ValueError(f"arc_probability must be in [0, 1], got {self.arc_probability}")
        if not self.z_range_m[0] < self.z_range_m[1]:
            raise ValueError(f"z_range_m must be (low, high) with low < high, got {self.z_range_m}")
        if self.margin_n < 0:
            raise ValueError(f"margin_n must be >= 0, got {self.margin_n}")


def _vertex(spec: RandomPathSpec, rng: np.random.Generator) -> np.ndarray:
    rho = spec.radius_m * np.sqrt(rng.uniform())
    phi = rng.uniform(0.0, 2 * np.pi)
    c = np.asarray(spec.center_m)
    z = rng.uniform(*spec.z_range_m)
    return np.array([c[0] + rho * np.cos(phi), c[1] + rho * np.sin(phi), z])


def _arc(a: np.ndarray, b: np.ndarray, rng: np.random.Generator, speed: float) -> ArcSegment:
    """An arc from a to b sweeping 60-180 deg about a random axis perpendicular to the chord."""
    chord = b - a
    c_len = float(np.linalg.norm(chord))
    e = chord / c_len
    helper = np.array([0.0, 0.0, 1.0]) if abs(e[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    k0 = np.cross(e, helper)
    k0 /= np.linalg.norm(k0)
    k1 = np.cross(e, k0)
    psi = rng.uniform(0, 2 * np.pi)
    axis = np.cos(psi) * k0 + np.sin(psi) * k1  # unit, perpendicular to the chord
    sweep = rng.uniform(np.pi / 3, np.pi)
    radius = c_len / (2 * np.sin(sweep / 2))
    # Turning a -> b positively about `axis` (sweep < pi) puts the centre on axis x chord's side.
    side = np.cross(axis, e)
    center = (a + b) / 2 + radius * np.cos(sweep / 2) * side
    duration = radius * sweep / speed
    return ArcSegment(tuple(a), tuple(b), tuple(center), tuple(axis), float(duration))


def _feasible(robot: RobotParams, path: PiecewisePath, speed: float, margin_n: float) -> bool:
    lo, hi = robot.cable.tension_min_n + margin_n, robot.cable.tension_max_n - margin_n
    for method in METHODS:
        ref = Reference(path, method, speed)
        t = ref.times(min(0.05, ref.duration_s / 400))
        p, _, a, _ = ref.sample(t)
        with np.errstate(all="ignore"):
            try:
                tension = solve_tensions(robot, make_q(p), make_q(a))
            except np.linalg.LinAlgError:
                return False
        if not (np.all(np.isfinite(tension)) and tension.min() >= lo and tension.max() <= hi):
            return False
    return True


def random_path(
    robot: RobotParams,
    rng: np.random.Generator,
    speed: float = 1.0,
    spec: RandomPathSpec | None = None,
    max_tries: int = 200,
    duration_s: float | None = None,
) -> PiecewisePath:
    """Draw a closed loop that every planner can run at ``speed`` with positive tension.

    ``duration_s`` (at speed 1) rescales the loop's timing to a fixed total, e.g. the paper
    loop's 80 s, so that episodes on random loops have a fixed length.

    Raises:
        ValueError: no feasible loop was found in ``max_tries`` draws (the spec asks for a
            region or speed the robot cannot serve).
    """
    spec = RandomPathSpec() if spec is None else spec
    speed = check_positive("speed", speed)
    for _ in range(max_tries):
        n = int(rng.integers(spec.n_segments[0], spec.n_segments[1] + 1))
        verts = [_vertex(spec, rng) for _ in range(n)]
        verts.append(verts[0])
        chords = [np.linalg.norm(b - a) for a, b in zip(verts[:-1], verts[1:], strict=True)]
        if min(chords) < spec.min_segment_m:
            continue
        segments = []
        for a, b in zip(verts[:-1], verts[1:], strict=True):
            if rng.uniform() < spec.arc_probability:
                segments.append(_arc(a, b, rng, spec.path_speed_m_s))
            else:
                length = float(np.linalg.norm(b - a))
                segments.append(LineSegment(tuple(a), tuple(b), length / spec.path_speed_m_s))
        if duration_s is not None:
            k = check_positive("duration_s", duration_s) / sum(s.duration_s for s in segments)
            segments = [type(s)(**{**s.__dict__, "duration_s": s.duration_s * k}) for s in segments]
        path = PiecewisePath("random", tuple(segments))
        if _feasible(robot, path, speed, spec.margin_n):
            return path
    raise ValueError(
        f"no tension-feasible random loop found in {max_tries} tries (speed={speed}, spec={spec})"
    )
