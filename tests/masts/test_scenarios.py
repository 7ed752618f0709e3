"""Obstacle scenarios of UCPR-Masts-v0 and the clearance they are judged by."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import lsq_linear

from ucpr_gym.envs.masts.v0 import UcprMastsEnv
from ucpr_gym.geometry import Box, Cylinder, segment_distances
from ucpr_gym.masts.clearance import segment_clearance
from ucpr_gym.masts.scenarios import obstacle_to_config, obstacles_from_config


def _exact_segment_box(a: np.ndarray, b: np.ndarray, box: Box) -> float:
    """Oracle: min |x − (a + t (b − a))| over x in the box, t in [0, 1] — a bounded linear
    least-squares problem in the box frame (exact, independent of the code under test)."""
    c, s = np.cos(box.yaw_rad), np.sin(box.yaw_rad)
    rot = np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])  # world -> box frame
    a_l = rot @ (a - np.asarray(box.center_m))
    d_l = rot @ (b - a)
    h = np.asarray(box.half_extents_m)
    res = lsq_linear(
        np.hstack([np.eye(3), -d_l[:, None]]),
        a_l,
        bounds=(np.r_[-h, 0.0], np.r_[h, 1.0]),
        tol=1e-12,
        method="bvls",
    )
    return float(np.linalg.norm(res.fun))


def test_collision_detection_matches_analytic_segment_box_1000_cases():
    rng = np.random.default_rng(0)
    exact, sim, planner = [], [], []
    for _ in range(1000):
        box = Box(
            tuple(rng.uniform(-0.3, 0.3, 3)),
            tuple(rng.uniform(0.01, 0.15, 3)),
            float(rng.uniform(-np.pi, np.pi)),
        )
        a, b = rng.uniform(-0.5, 0.5, 3), rng.uniform(-0.5, 0.5, 3)
        exact.append(_exact_segment_box(a, b, box))
        sim.append(segment_distances(a[None], b[None], [box])[0, 0])  # UcprSim.clearance
        planner.append(segment_clearance(a, b, [box])[0])
    exact, sim, planner = map(np.asarray, (exact, sim, planner))
    hits = exact < 1e-9
    assert 50 < hits.sum() < 950  # both outcomes are exercised
    for got in (sim, planner):
        np.testing.assert_allclose(got, exact, atol=1e-6)
        clear = exact > 1e-6
        assert np.array_equal((got <= 1e-9)[hits | clear], hits[hits | clear])


def test_planner_clearance_matches_geometry_for_cylinders():
    rng = np.random.default_rng(1)
    cyl = [
        Cylinder(
            tuple(rng.uniform(-0.3, 0.3, 3)),
            float(rng.uniform(0.02, 0.1)),
            float(rng.uniform(0.05, 0.5)),
        )
        for _ in range(3)
    ]
    a, b = rng.uniform(-0.5, 0.5, (300, 3)), rng.uniform(-0.5, 0.5, (300, 3))
    np.testing.assert_allclose(
        segment_clearance(a, b, cyl), segment_distances(a, b, cyl), atol=1e-6
    )


@pytest.fixture(scope="module")
def env():
    e = UcprMastsEnv()
    yield e
    e.close()


def _check_scenarios(env, seeds):
    gen = env.generator
    r = gen.robot.base_radius_m
    for seed in seeds:
        sc = gen.sample(np.random.default_rng(seed))
        assert 1 <= len(sc.obstacles) <= env.max_obstacles
        assert sc.nominal_min_clearance_m == 0.0  # the fixed masts hit an obstacle
        assert sc.planned_min_clearance_m >= gen.accept_clearance_m  # the planner solves it
        assert sc.planned_min_tension_n >= gen.robot.cable.tension_min_n
        for o in sc.obstacles:
            c = np.asarray(o.center_m)
            assert np.hypot(*c[:2]) < r - 0.06 and 2 * c[2] < min(gen.robot.mast_heights_m)
        # Replaying it reproduces it.
        assert obstacles_from_config([obstacle_to_config(o) for o in sc.obstacles]) == sc.obstacles


def test_generated_scenarios_collide_fixed_and_are_solved(env):
    _check_scenarios(env, range(4))
    assert env.generator.stats.accepted >= 4


@pytest.mark.slow
def test_generated_scenarios_100_seeds(env, report):
    _check_scenarios(env, range(100, 200))
    stats = env.generator.stats
    report(f"rejection: {stats}, planner rejection rate {stats.planner_rejection_rate}")


def test_generator_is_seeded(env):
    a = env.generator.sample(np.random.default_rng(7)).obstacles
    b = env.generator.sample(np.random.default_rng(7)).obstacles
    assert a == b


def test_obstacle_config_validation():
    with pytest.raises(ValueError, match="'type'"):
        obstacles_from_config([{"type": "cone"}])
    with pytest.raises(ValueError, match="obstacle 0"):
        obstacles_from_config([{"type": "box", "center_m": (0, 0, 0)}])


@pytest.mark.parametrize("cap", [0.02, 0.04, 0.1])
def test_capped_clearance_is_the_capped_distance(cap):
    """segment_clearance with cap_m (the bounding-cylinder cull) equals min(distance, cap)
    for boxes, cylinders and spheres, segments near and far."""
    from ucpr_gym.geometry import Sphere

    rng = np.random.default_rng(3)
    obstacles = [
        Box((0.1, 0.05, 0.15), (0.05, 0.07, 0.15), 0.4),
        Cylinder((-0.1, 0.0, 0.12), 0.04, 0.24),
        Sphere((0.0, 0.2, 0.3), 0.05),
    ]
    a = np.column_stack([rng.uniform(-0.4, 0.4, (3000, 2)), rng.uniform(0.0, 0.3, 3000)])
    b = np.column_stack([rng.uniform(-0.6, 0.6, (3000, 2)), rng.uniform(0.2, 0.8, 3000)])
    full = segment_clearance(a, b, obstacles, 16)
    capped = segment_clearance(a, b, obstacles, 16, cap_m=cap)
    np.testing.assert_array_equal(capped, np.minimum(full, cap))
    assert np.any(full < cap) and np.any(full > cap)
