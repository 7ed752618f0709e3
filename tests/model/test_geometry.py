"""Obstacles and segment distances against brute force."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ucpr_gym.geometry import (
    Box,
    Cylinder,
    Sphere,
    point_distance,
    segment_distance,
    segment_distances,
)

OBSTACLES = [
    Sphere((0.1, -0.05, 0.3), 0.05),
    Box((0.0, 0.1, 0.2), (0.05, 0.02, 0.08), yaw_rad=0.4),
    Cylinder((-0.1, 0.0, 0.25), 0.04, 0.12),
]


def test_point_distance_known_values():
    s, b, c = Sphere((0, 0, 0), 1.0), Box((0, 0, 0), (1, 2, 3)), Cylinder((0, 0, 0), 1.0, 2.0)
    assert point_distance(s, np.array([3.0, 0, 0])) == pytest.approx(2.0)
    assert point_distance(s, np.array([0.5, 0, 0])) == 0.0
    assert point_distance(b, np.array([2.0, 3.0, 3.0])) == pytest.approx(math.sqrt(2))
    assert point_distance(b, np.array([0.5, 0.5, 0.5])) == 0.0
    assert point_distance(c, np.array([4.0, 0.0, 0.0])) == pytest.approx(3.0)
    assert point_distance(c, np.array([0.0, 0.0, 3.0])) == pytest.approx(2.0)
    assert point_distance(c, np.array([4.0, 0.0, 5.0])) == pytest.approx(5.0)
    rot = Box((0, 0, 0), (1, 0.1, 0.1), yaw_rad=math.pi / 2)
    assert point_distance(rot, np.array([0.0, 0.95, 0.0])) == 0.0
    assert point_distance(rot, np.array([1.05, 0.0, 0.0])) == pytest.approx(0.95)


@pytest.mark.parametrize("obstacle", OBSTACLES, ids=["sphere", "box", "cylinder"])
def test_segment_distance_matches_dense_sampling(obstacle):
    rng = np.random.default_rng(1)
    a = rng.uniform(-0.3, 0.3, (200, 3)) + [0, 0, 0.25]
    b = rng.uniform(-0.3, 0.3, (200, 3)) + [0, 0, 0.25]
    got = segment_distance(obstacle, a, b)
    t = np.linspace(0, 1, 4001)
    pts = a[:, None, :] + t[None, :, None] * (b - a)[:, None, :]
    brute = point_distance(obstacle, pts).min(axis=1)
    assert np.all(got <= brute + 1e-12)  # never above any sampled point
    assert np.allclose(got, brute, atol=2e-5)  # sampling step is 0.15 mm at most
    assert np.any(got == 0.0) and np.any(got > 0.05)


def test_segment_distances_shape_and_degenerate_segment():
    a = np.array([[0.0, 0.0, 0.0], [0.3, 0.3, 0.3]])
    d = segment_distances(a, a, OBSTACLES)
    assert d.shape == (2, 3)
    assert np.allclose(d, [[point_distance(o, p) for o in OBSTACLES] for p in a])
    assert segment_distances(a, a, []).shape == (2, 0)


def test_segment_distances_mixed_types_equal_one_by_one():
    rng = np.random.default_rng(5)
    a, b = rng.uniform(-0.3, 0.3, (7, 3)), rng.uniform(-0.3, 0.3, (7, 3)) + [0, 0, 0.3]
    obstacles = [*OBSTACLES, Sphere((0.0, 0.0, 0.1), 0.02), Box((0.1, 0.1, 0.1), (0.01,) * 3)]
    together = segment_distances(a, b, obstacles)
    one_by_one = np.stack([segment_distance(o, a, b) for o in obstacles], axis=-1)
    assert np.array_equal(together, one_by_one)
    with pytest.raises(TypeError):
        segment_distances(a, b, ["wall"])


@pytest.mark.parametrize(
    "make",
    [
        lambda: Sphere((0, 0, 0), 0.0),
        lambda: Sphere((0, 0), 1.0),
        lambda: Box((0, 0, 0), (1, -1, 1)),
        lambda: Cylinder((0, 0, math.nan), 1, 1),
        lambda: Cylinder((0, 0, 0), 1, 0),
    ],
)
def test_bad_obstacles_raise(make):
    with pytest.raises(ValueError):
        make()
