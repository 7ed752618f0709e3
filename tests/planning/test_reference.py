"""The planned reference: boundary conditions, a repeatable closed loop, speed scaling and
consistent derivatives (finite differences of p → v → a → j)."""

from __future__ import annotations

import numpy as np
import pytest

from ucpr_gym.planning.paths.reference import METHODS, Reference
from ucpr_gym.planning.paths.segments import paper_path

PLANNED = [m for m in METHODS if m != "unplanned"]


@pytest.mark.parametrize("method", PLANNED)
def test_starts_and_ends_at_rest_on_the_path(method):
    path = paper_path()
    ref = Reference(path, method)
    p, v, a, _ = ref.sample([0.0, ref.duration_s])
    np.testing.assert_allclose(p, path.sample([0.0, path.duration_s])[0], atol=1e-12)
    np.testing.assert_allclose(p[0], path.start_m, atol=1e-12)
    np.testing.assert_allclose(v, 0.0, atol=1e-12)
    np.testing.assert_allclose(a, 0.0, atol=1e-9)


@pytest.mark.parametrize("method", METHODS)
def test_closed_loop_repeats_continuously(method):
    ref = Reference(paper_path(), method)
    assert ref.scaled_path.closed
    start, end = ref.sample([0.0]), ref.sample([ref.duration_s])
    np.testing.assert_allclose(end[0], start[0], atol=1e-12)  # position closes
    if method != "unplanned":  # the planned loop also rests at both ends: v, a match
        for k in (1, 2):
            np.testing.assert_allclose(end[k], start[k], atol=1e-9)


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("speed", [0.5, 3.0])
def test_speed_scales_time_velocity_acceleration_and_jerk(method, speed, rng):
    path = paper_path()
    slow, fast = Reference(path, method, 1.0), Reference(path, method, speed)
    assert fast.duration_s == pytest.approx(slow.duration_s / speed, rel=1e-15)
    t = rng.uniform(0.0, fast.duration_s, 200)
    p1, v1, a1, j1 = slow.sample(speed * t)
    p2, v2, a2, j2 = fast.sample(t)
    np.testing.assert_allclose(p2, p1, atol=1e-12)
    np.testing.assert_allclose(v2, speed * v1, atol=1e-12)
    np.testing.assert_allclose(a2, speed**2 * a1, atol=1e-12)
    np.testing.assert_allclose(j2, speed**3 * j1, atol=1e-10)


def _away_from_switches(ref: Reference, t: np.ndarray, gap_s: float) -> np.ndarray:
    """Times at least ``gap_s`` from every knot of every axis (and from double-S phase
    switches, found where the jerk changes between t ± gap)."""
    knots = np.concatenate([ref.scaled_path.knot_times_s(axis) for axis in range(3)])
    t = t[np.min(np.abs(t[:, None] - knots[None, :]), axis=1) > gap_s]
    j_lo, j_hi = ref.sample(t - gap_s)[3], ref.sample(t + gap_s)[3]
    jerk_scale = np.abs(ref.sample(t)[3]).max()
    smooth = np.all(np.abs(j_hi - j_lo) < 0.5 * jerk_scale + 1e-12, axis=1)
    return t[smooth]


@pytest.mark.parametrize("method", PLANNED)
def test_derivatives_are_consistent_finite_differences(method, rng):
    ref = Reference(paper_path(), method, 2.0)
    h = 1e-4
    t = _away_from_switches(ref, rng.uniform(0.0, ref.duration_s, 400), 10 * h)
    assert t.size > 100
    _, v, a, j = ref.sample(t)
    up, down = ref.sample(t + h), ref.sample(t - h)
    for k, (value, name) in enumerate(((v, "v"), (a, "a"), (j, "j"))):
        fd = (up[k] - down[k]) / (2 * h)  # central difference of the lower derivative
        scale = np.abs(value).max()
        np.testing.assert_allclose(fd, value, atol=1e-5 * scale + 1e-12, err_msg=name)


def test_unplanned_is_the_given_path():
    path = paper_path()
    ref = Reference(path, "unplanned", 2.0)
    t = np.linspace(0.0, ref.duration_s, 97)
    for got, want in zip(ref.sample(t), path.scaled(2.0).sample(t), strict=True):
        np.testing.assert_array_equal(got, want)


def test_times_cover_the_duration():
    ref = Reference(paper_path(), "quintic", 3.0)  # 80 s / 3: not a multiple of 0.02 s
    t = ref.times(0.02)
    assert t[0] == 0.0 and t[-1] == pytest.approx(ref.duration_s, abs=1e-12)
    np.testing.assert_allclose(np.diff(t)[:-1], 0.02, atol=1e-12)
    assert 0.0 < np.diff(t)[-1] <= 0.02 + 1e-12
