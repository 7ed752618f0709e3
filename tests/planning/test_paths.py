"""The given path (paper eq. 20-22), per-axis knots, references and the speed factor."""

from __future__ import annotations

import numpy as np
import pytest
import yaml

from ucpr_gym.config_io import ConfigError
from ucpr_gym.planning.paths.deviation import arc_distance_m, path_deviation_m
from ucpr_gym.planning.paths.peaks import segment_peaks
from ucpr_gym.planning.paths.reference import METHODS, Reference
from ucpr_gym.planning.paths.segments import load_path, paper_path, path_from_dict


def paper_eq_20_22_mm(t: np.ndarray) -> np.ndarray:
    """The paper's eq. 20-22 literally (mm)."""
    w = np.pi / 40
    x = np.piecewise(
        t,
        [t <= 10, (t > 10) & (t <= 20), (t > 20) & (t <= 60), (t > 60) & (t <= 70), t > 70],
        [
            lambda t: 10 * t,
            100.0,
            lambda t: 100 * np.cos(w * (t - 20)),
            -100.0,
            lambda t: 10 * t - 800,
        ],
    )
    y = np.piecewise(t, [(t > 20) & (t <= 60)], [lambda t: -100 * np.sin(w * (t - 20)), 0.0])
    z = np.piecewise(
        t,
        [t <= 10, (t > 10) & (t <= 20), (t > 20) & (t <= 60), (t > 60) & (t <= 70), t > 70],
        [300.0, lambda t: -10 * t + 400, 200.0, lambda t: 10 * t - 400, 300.0],
    )
    return np.column_stack([x, y, z])


def test_paper_path_equals_eq_20_22(rng):
    path = paper_path()
    assert path.closed and path.duration_s == 80.0 and len(path.segments) == 6
    t = np.sort(rng.uniform(0, 80, 1000))
    np.testing.assert_allclose(1e3 * path.sample(t)[0], paper_eq_20_22_mm(t), atol=1e-9)
    expected_vertices = [
        [0, 0, 300],
        [100, 0, 300],
        [100, 0, 200],
        [0, -100, 200],
        [-100, 0, 200],
        [-100, 0, 300],
        [0, 0, 300],
    ]
    np.testing.assert_allclose(1e3 * path.vertices_m, expected_vertices, atol=1e-12)


def test_unplanned_velocity_is_derivative(rng):
    path = paper_path()
    t = rng.uniform(0.01, 79.99, 500)
    t = t[np.min(np.abs(t[:, None] - path.vertex_times_s), axis=1) > 1e-3]
    h = 1e-5
    num = (path.sample(t + h)[0] - path.sample(t - h)[0]) / (2 * h)
    np.testing.assert_allclose(path.sample(t)[1], num, atol=1e-8)


def test_knots_per_axis_as_the_paper():
    path = paper_path()
    # X passes P3 (t = 40 s) with continuous non-zero velocity: not a knot.
    assert path.knot_times_s(0).tolist() == [0, 10, 20, 60, 70, 80]
    assert path.knot_times_s(1).tolist() == [0, 10, 20, 40, 60, 70, 80]
    assert path.knot_times_s(2).tolist() == [0, 10, 20, 40, 60, 70, 80]


@pytest.mark.parametrize("method", [m for m in METHODS if m != "unplanned"])
def test_planned_reference_rest_at_knots_and_continuous(method):
    path = paper_path()
    ref = Reference(path, method)
    for axis in range(3):
        knots = path.knot_times_s(axis)
        p, v, a, _ = ref.sample(knots)
        np.testing.assert_allclose(p[:, axis], path.sample(knots)[0][:, axis], atol=1e-12)
        np.testing.assert_allclose(v[:, axis], 0, atol=1e-12)
        np.testing.assert_allclose(a[:, axis], 0, atol=1e-9)
    # p, v, a continuous across every knot.
    for t_k in path.vertex_times_s[1:-1]:
        before, after = ref.sample([t_k - 1e-7]), ref.sample([t_k + 1e-7])
        for k in range(3):
            np.testing.assert_allclose(before[k], after[k], atol=1e-5)


def test_speed_time_scales(rng):
    path = paper_path()
    r1, r2 = Reference(path, "quintic", 1.0), Reference(path, "quintic", 2.0)
    assert r2.duration_s == 40.0
    t = rng.uniform(0, 40, 100)
    p1, v1, a1, j1 = r1.sample(2 * t)
    p2, v2, a2, j2 = r2.sample(t)
    np.testing.assert_allclose(p2, p1, atol=1e-12)
    np.testing.assert_allclose(v2, 2 * v1, atol=1e-12)
    np.testing.assert_allclose(a2, 4 * a1, atol=1e-12)
    np.testing.assert_allclose(j2, 8 * j1, atol=1e-10)


def test_x_plan_over_the_arc_is_one_quintic():
    ref = Reference(paper_path(), "quintic")
    seg = [s for s in ref.axis_segments(0) if s.t0_s == 20.0][0]
    assert seg.t1_s == 60.0 and seg.profile.p0 == pytest.approx(0.1)
    assert seg.profile.p1 == pytest.approx(-0.1)
    peaks = {(s.axis, s.t0_s): s for s in segment_peaks(ref)}
    assert peaks[("x", 20.0)].v_peak_m_s == pytest.approx(15 / 8 * 0.2 / 40, rel=1e-6)
    assert peaks[("x", 20.0)].t_v_peak_s == pytest.approx(40.0)


def test_arc_deviation(rng):
    path = paper_path()
    arc = path.segments[2]
    pts = path.sample(rng.uniform(20, 40, 50))[0]
    np.testing.assert_allclose(arc_distance_m(arc, pts), 0, atol=1e-12)
    assert arc_distance_m(arc, np.array([[0.0, 0.0, 0.2]]))[0] == pytest.approx(0.1)
    assert arc_distance_m(arc, np.array([[0.0, 0.1, 0.2]]))[0] == pytest.approx(0.1 * np.sqrt(2))
    geo, timed = path_deviation_m(Reference(path, "quintic"), (2, 3))
    assert 0 < geo <= timed < 0.05


def test_sample_outside_duration_raises():
    ref = Reference(paper_path(), "quintic", 2.0)
    with pytest.raises(ValueError, match=r"sample time 40.5 s outside \[0, 40.0\] s"):
        ref.sample([40.5])
    with pytest.raises(ValueError, match="unknown method 'linear'"):
        Reference(paper_path(), "linear")
    with pytest.raises(ValueError, match="speed must be a finite number > 0, got 0"):
        Reference(paper_path(), "quintic", 0)


def _write(tmp_path, data):
    p = tmp_path / "path.yaml"
    p.write_text(yaml.safe_dump(data))
    return p


def test_user_path_roundtrip(tmp_path):
    data = {
        "name": "square",
        "start_m": [0, 0, 0.25],
        "segments": [
            {"type": "line", "to_m": [0.05, 0, 0.25], "duration_s": 2},
            {"type": "line", "to_m": [0.05, 0.05, 0.25], "duration_s": 2},
            {
                "type": "arc",
                "to_m": [0, 0, 0.25],
                "center_m": [0.025, 0.025, 0.25],
                "axis": [0, 0, 1],
                "duration_s": 3,
            },
        ],
    }
    path = load_path(_write(tmp_path, data))
    assert path.closed and path.duration_s == 7
    assert path.segments[2].angle_rad == pytest.approx(np.pi)
    ref = Reference(path, "cycloid")
    p = ref.sample(ref.times(0.01))[0]
    np.testing.assert_allclose(p[-1], [0, 0, 0.25], atol=1e-12)


@pytest.mark.parametrize(
    ("data", "match"),
    [
        ({"start_m": [0, 0, 0.3], "segments": []}, "non-empty list"),
        (
            {"start_m": [0, 0], "segments": [{"type": "line", "to_m": [0, 0, 0], "duration_s": 1}]},
            "start_m: expected a list of 3",
        ),
        ({"start_m": [0, 0, 0.3], "segments": [{"type": "spline"}]}, "expected 'line' or 'arc'"),
        (
            {
                "start_m": [0, 0, 0.3],
                "segments": [{"type": "line", "to_m": [0, 0, 0], "duration_s": 0}],
            },
            "duration_s: must be",
        ),
        (
            {
                "start_m": [0, 0, 0.3],
                "segments": [{"type": "line", "to_m": [0, 0, 0], "duration_s": 1, "speed": 2}],
            },
            "unknown key",
        ),
        (
            {
                "start_m": [0.1, 0, 0.3],
                "segments": [
                    {
                        "type": "arc",
                        "to_m": [0, 0.2, 0.3],
                        "center_m": [0, 0, 0.3],
                        "axis": [0, 0, 1],
                        "duration_s": 1,
                    }
                ],
            },
            "equal radii",
        ),
        (
            {
                "start_m": [0.1, 0, 0.3],
                "segments": [
                    {
                        "type": "arc",
                        "to_m": [0, 0.1, 0.3],
                        "center_m": [0, 0, 0.3],
                        "axis": [1, 0, 0],
                        "duration_s": 1,
                    }
                ],
            },
            "not perpendicular",
        ),
        ({"start_m": [0, 0, 0.3], "segs": []}, "unknown key"),
    ],
)
def test_bad_paths(tmp_path, data, match):
    with pytest.raises(ConfigError, match=match):
        load_path(_write(tmp_path, data))


def test_path_from_dict_requires_mapping():
    with pytest.raises(ConfigError, match="expected a mapping"):
        path_from_dict([1, 2])
