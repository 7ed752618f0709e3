"""Tests of the 1-D time laws (paper eq. 23-47) against theory and against ruckig."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ucpr_gym.planning.profiles import PROFILES, Cycloid, DoubleS, Quintic, make_profile

REST_CASES = [
    (0.0, 1.0, 2.0),
    (0.3, -0.7, 0.5),
    (-2.0, 5.0, 13.0),
    (1.5, 1.5, 3.0),
    (0.1, 0.1 + 1e-3, 1e-2),
    (100.0, -100.0, 40.0),
]


def _all_rest_profiles() -> list:
    out = [make_profile(name, *case) for name in PROFILES for case in REST_CASES]
    out += [DoubleS(0.2, -1.3, 1.7, b=0.4, c=0.1), DoubleS(0.0, 2.0, 1.0, b=0.5, c=0.5)]
    out += [
        DoubleS.from_limits(0.0, 1.0, 1.0, 2.0, 8.0),
        DoubleS.from_limits(3.0, -1.0, 2.0, 1.0, 3.0),
    ]
    return out


def _book_feasible(p0, p1, a_max, j_max, v0, v1) -> bool:
    """Biagiotti & Melchiorri eq. 3.17-3.18 after the sign conversion (independent of module)."""
    if p1 == p0:  # not drawn at random; covered by test_limit_driven_special_cases
        return False
    e = 1.0 if p1 > p0 else -1.0
    dq, w0, w1 = e * (p1 - p0), e * v0, e * v1
    tj = min(math.sqrt(abs(w1 - w0) / j_max), a_max / j_max)
    if tj == a_max / j_max:
        return dq > 0.5 * (w0 + w1) * (tj + abs(w1 - w0) / a_max)
    return dq > tj * (w0 + w1)


def _ruckig_duration(p0, p1, v_max, a_max, j_max, v0, v1) -> float:
    ruckig = pytest.importorskip("ruckig")
    inp = ruckig.InputParameter(1)
    inp.current_position, inp.target_position = [p0], [p1]
    inp.current_velocity, inp.target_velocity = [v0], [v1]
    inp.current_acceleration, inp.target_acceleration = [0.0], [0.0]
    inp.max_velocity, inp.max_acceleration, inp.max_jerk = [v_max], [a_max], [j_max]
    traj = ruckig.Trajectory(1)
    result = ruckig.Ruckig(1).calculate(inp, traj)
    assert result == ruckig.Result.Working
    return traj.duration


def _limit_cases(n: int = 80) -> list[tuple[float, ...]]:
    """Random (p0, p1, v_max, a_max, j_max, v0, v1): long and short moves, zero and non-zero v."""
    rng = np.random.default_rng(20240607)
    cases = []
    for k in range(n):
        v_max, a_max, j_max = rng.uniform(0.2, 3.0), rng.uniform(0.2, 3.0), rng.uniform(0.5, 20.0)
        dist = rng.choice([rng.uniform(1e-3, 0.3), rng.uniform(0.3, 3.0), rng.uniform(3.0, 20.0)])
        p0 = rng.uniform(-5.0, 5.0)
        p1 = p0 + dist * rng.choice([-1.0, 1.0])
        v0, v1 = rng.uniform(-v_max, v_max, 2)
        if k % 3 == 0:
            v0 = v1 = 0.0
        elif k % 3 == 2:  # one boundary at rest
            v0, v1 = (v0, 0.0) if k % 2 else (0.0, v1)
        cases.append((p0, p1, v_max, a_max, j_max, float(v0), float(v1)))
    return cases


LIMIT_CASES = _limit_cases()
FEASIBLE = [c for c in LIMIT_CASES if _book_feasible(c[0], c[1], c[3], c[4], c[5], c[6])]
INFEASIBLE = [c for c in LIMIT_CASES if c not in FEASIBLE]


# ---------------------------------------------------------------- common behaviour


@pytest.mark.parametrize("prof", _all_rest_profiles(), ids=repr)
def test_rest_to_rest_boundaries(prof):
    p, v, a, _ = prof(np.array([0.0, prof.duration_s]))
    scale = max(1.0, abs(prof.p1 - prof.p0))
    np.testing.assert_allclose(p, [prof.p0, prof.p1], rtol=0, atol=1e-12 * scale * 100)
    np.testing.assert_allclose(v, 0.0, atol=1e-12 * scale / prof.duration_s * 100)
    np.testing.assert_allclose(a, 0.0, atol=1e-12 * scale / prof.duration_s**2 * 100)
    assert prof.name in PROFILES and isinstance(prof.name, str)


@pytest.mark.parametrize("prof", _all_rest_profiles(), ids=repr)
def test_derivatives_by_central_differences(prof):
    rng = np.random.default_rng(7)
    big_t = prof.duration_s
    h = 1e-5 * big_t
    t = rng.uniform(2 * h, big_t - 2 * h, 200)
    if isinstance(prof, DoubleS):  # jerk jumps at phase boundaries: keep a 2h margin from them
        edges = np.cumsum(prof.phase_durations_s)
        t = t[np.min(np.abs(t[:, None] - edges[None, :]), axis=1) > 2 * h]
    out, plus, minus = prof(t), prof(t + h), prof(t - h)
    for k in range(3):
        numeric = (plus[k] - minus[k]) / (2 * h)
        scale = np.max(np.abs(out[k + 1])) + abs(prof.p1 - prof.p0) / big_t ** (k + 1)
        np.testing.assert_allclose(numeric, out[k + 1], rtol=0, atol=1e-5 * scale)


@pytest.mark.parametrize("prof", _all_rest_profiles(), ids=repr)
def test_output_shape_and_dtype(prof):
    big_t = prof.duration_s
    for t in (0.5 * big_t, [0.0, big_t], np.full((2, 3), 0.3 * big_t)):
        res = prof(t)
        assert len(res) == 4
        for x in res:
            assert isinstance(x, np.ndarray) and x.dtype == np.float64
            assert x.shape == np.shape(t)


def test_time_tolerance_at_ends():
    prof = Quintic(0.0, 1.0, 2.0)
    p, *_ = prof([-1e-10, 2.0 + 1e-10])
    np.testing.assert_allclose(p, [0.0, 1.0], atol=1e-12)


# ---------------------------------------------------------------- quintic and cycloid


def test_quintic_general_boundaries():
    rng = np.random.default_rng(3)
    for _ in range(20):
        p0, p1, v0, v1, a0, a1 = rng.uniform(-3, 3, 6)
        big_t = rng.uniform(0.1, 5.0)
        prof = Quintic(p0, p1, big_t, v0=v0, v1=v1, a0=a0, a1=a1)
        p, v, a, _ = prof([0.0, big_t])
        np.testing.assert_allclose(p, [p0, p1], atol=1e-10)
        np.testing.assert_allclose(v, [v0, v1], atol=1e-10)
        np.testing.assert_allclose(a, [a0, a1], atol=1e-9)
        t = rng.uniform(1e-3 * big_t, 0.999 * big_t, 50)
        h = 1e-5 * big_t
        for k in range(3):
            numeric = (prof(t + h)[k] - prof(t - h)[k]) / (2 * h)
            np.testing.assert_allclose(numeric, prof(t)[k + 1], rtol=1e-6, atol=1e-6)


@pytest.mark.parametrize(("p0", "p1", "big_t"), [c for c in REST_CASES if c[0] != c[1]])
def test_quintic_and_cycloid_peaks(p0, p1, big_t):
    dp = abs(p1 - p0)
    t = np.linspace(0.0, big_t, 200_001)
    _, v, a, _ = Quintic(p0, p1, big_t)(t)
    assert np.max(np.abs(v)) == pytest.approx(15 / 8 * dp / big_t, rel=1e-4)
    assert abs(v[100_000]) == pytest.approx(15 / 8 * dp / big_t, rel=1e-9)
    assert np.max(np.abs(a)) == pytest.approx(10 / math.sqrt(3) * dp / big_t**2, rel=1e-4)
    _, v, a, _ = Cycloid(p0, p1, big_t)(t)
    assert np.max(np.abs(v)) == pytest.approx(2 * dp / big_t, rel=1e-4)
    assert np.max(np.abs(a)) == pytest.approx(2 * math.pi * dp / big_t**2, rel=1e-4)
    assert np.sign(v[100_000]) == np.sign(p1 - p0)


# ---------------------------------------------------------------- fixed-ratio double-S


@pytest.mark.parametrize(("b", "c"), [(1 / 3, 1 / 4), (0.4, 0.1), (0.2, 0.45), (0.5, 0.5)])
@pytest.mark.parametrize(("p0", "p1", "big_t"), [(0.0, 0.1, 10.0), (2.0, -1.0, 3.0)])
def test_double_s_fixed_ratio_plateaus(b, c, p0, p1, big_t):
    prof = DoubleS(p0, p1, big_t, b=b, c=c)
    dg = p1 - p0
    v_eq = dg / ((1 - b) * big_t)  # eq. 31
    a_eq = dg / (b * (1 - b) * (1 - c) * big_t**2)  # eq. 32
    j_eq = dg / (b**2 * c * (1 - b) * (1 - c) * big_t**3)  # eq. 33
    t1, t2, t4 = c * b * big_t, (1 - 2 * c) * b * big_t, (1 - 2 * b) * big_t
    np.testing.assert_allclose(prof.phase_durations_s, [t1, t2, t1, t4, t1, t2, t1], atol=1e-14)
    assert (prof.v_max, prof.a_max, prof.j_max) == pytest.approx((v_eq, a_eq, j_eq), rel=1e-12)
    edges = np.concatenate(([0.0], np.cumsum(prof.phase_durations_s)))
    mid = 0.5 * (edges[:-1] + edges[1:])
    _, v, a, j = prof(mid)
    used = np.diff(edges) > 0  # with b = 1/2 or c = 1/2 some phases have zero length
    j_paper = np.array([j_eq, 0, -j_eq, 0, -j_eq, 0, j_eq])  # eq. 44
    np.testing.assert_allclose(j[used], j_paper[used], rtol=1e-12, atol=0)
    if t2 > 0:
        np.testing.assert_allclose(a[[1, 5]], [a_eq, -a_eq], rtol=1e-12)
    if t4 > 0:
        assert v[3] == pytest.approx(v_eq, rel=1e-12)
    t = np.linspace(0.0, big_t, 100_001)
    _, v, a, _ = prof(t)
    assert np.max(np.abs(v)) == pytest.approx(abs(v_eq), rel=1e-9)
    assert np.max(np.abs(a)) == pytest.approx(abs(a_eq), rel=1e-9)


def test_double_s_zero_displacement_is_stationary():
    p, v, a, j = DoubleS(1.5, 1.5, 2.0)(np.linspace(0.0, 2.0, 101))
    np.testing.assert_array_equal(p, 1.5)
    for x in (v, a, j):
        np.testing.assert_array_equal(x, 0.0)


def _assert_phase_continuity(prof: DoubleS) -> None:
    edges = np.cumsum(prof.phase_durations_s)[:-1]
    edges = edges[(edges > 1e-8) & (edges < prof.duration_s - 1e-8)]
    dt = 1e-9
    lo, hi = prof(edges - dt), prof(edges + dt)
    jm, am = abs(prof.j_max) + 1e-300, abs(prof.a_max)
    vm = max(abs(prof.v_max), abs(prof.v0), abs(prof.v1))
    for k, bound in enumerate((vm, am, jm)):  # |x(t+dt) - x(t-dt)| <= 2 dt max|x'| (+ rounding)
        np.testing.assert_array_less(np.abs(hi[k] - lo[k]), 2 * dt * bound * 1.01 + 1e-12)


@pytest.mark.parametrize(
    "prof", [p for p in _all_rest_profiles() if isinstance(p, DoubleS)], ids=repr
)
def test_double_s_phase_continuity(prof):
    _assert_phase_continuity(prof)


# ---------------------------------------------------------------- limit-driven double-S


def test_limit_cases_cover_all_regimes():
    assert len(FEASIBLE) >= 30 and len(INFEASIBLE) >= 3
    profs = [DoubleS.from_limits(*c) for c in FEASIBLE]
    pairs = list(zip(profs, FEASIBLE, strict=True))
    v_reached = [math.isclose(abs(p.v_max), c[2], rel_tol=1e-12) for p, c in pairs]
    a_reached = [math.isclose(abs(p.a_max), c[3], rel_tol=1e-12) for p, c in pairs]
    assert 5 <= sum(v_reached) <= len(profs) - 5
    assert 5 <= sum(a_reached) <= len(profs) - 5
    assert sum(c[5] != 0.0 or c[6] != 0.0 for c in FEASIBLE) >= 10
    assert sum(c[1] < c[0] for c in FEASIBLE) >= 10


def test_limit_driven_duration_equals_ruckig():
    compared = 0
    for case in FEASIBLE:
        prof = DoubleS.from_limits(*case)
        assert prof.duration_s == pytest.approx(_ruckig_duration(*case), rel=1e-6), case
        compared += 1
    assert compared >= 20


@pytest.mark.parametrize("case", FEASIBLE[:40])
def test_limit_driven_respects_limits_and_boundaries(case):
    p0, p1, v_max, a_max, j_max, v0, v1 = case
    prof = DoubleS.from_limits(*case)
    t = np.linspace(0.0, prof.duration_s, 20_001)
    p, v, a, j = prof(t)
    tol = 1 + 1e-9
    assert np.max(np.abs(v)) <= v_max * tol
    assert np.max(np.abs(a)) <= a_max * tol
    assert np.max(np.abs(j)) <= j_max * tol
    scale = max(1.0, abs(p1 - p0))
    np.testing.assert_allclose(p[[0, -1]], [p0, p1], atol=1e-11 * scale)
    np.testing.assert_allclose(v[[0, -1]], [v0, v1], atol=1e-11 * v_max)
    np.testing.assert_allclose(a[[0, -1]], 0.0, atol=1e-11 * a_max)
    if abs(prof.v_max) >= max(abs(v0), abs(v1)):
        assert np.max(np.abs(v)) == pytest.approx(abs(prof.v_max), rel=1e-6)
    _assert_phase_continuity(prof)
    e = np.sign(p1 - p0)
    if e * v0 >= 0 and e * v1 >= 0:  # no overshoot of p1 (nor backing up behind p0)
        assert np.all(e * (p - p1) <= 1e-12 * scale)
        assert np.all(e * (p - p0) >= -1e-12 * scale)


def test_limit_driven_rejects_infeasible_cases():
    for case in INFEASIBLE:
        with pytest.raises(ValueError, match="too short"):
            DoubleS.from_limits(*case)


def test_limit_driven_special_cases():
    still = DoubleS.from_limits(2.0, 2.0, 1.0, 1.0, 1.0)
    assert still.duration_s == 0.0
    p, v, a, j = still(0.0)
    assert (p, v, a, j) == (2.0, 0.0, 0.0, 0.0)
    cruise = DoubleS.from_limits(0.0, 3.0, 1.5, 1.0, 1.0, v0=1.5, v1=1.5)
    assert cruise.duration_s == pytest.approx(2.0, rel=1e-12)
    back = DoubleS.from_limits(1.0, 1.0, 1.0, 1.0, 1.0, v0=-0.5)  # dip below p0, return at rest
    p, v, _, _ = back([0.0, back.duration_s])
    np.testing.assert_allclose(p, 1.0, atol=1e-12)
    np.testing.assert_allclose(v, [-0.5, 0.0], atol=1e-12)
    assert back.duration_s == pytest.approx(
        _ruckig_duration(1.0, 1.0, 1.0, 1.0, 1.0, -0.5, 0.0), rel=1e-6
    )
    # Rest to rest, v_max and a_max both reached: T = dq/v + v/a + a/j (Biagiotti eq. 3.25).
    prof = DoubleS.from_limits(0.0, -10.0, 2.0, 1.0, 4.0)
    assert prof.duration_s == pytest.approx(10 / 2 + 2 / 1 + 1 / 4, rel=1e-12)
    assert (prof.v_max, prof.a_max, prof.j_max) == pytest.approx((-2.0, -1.0, -4.0))


# ---------------------------------------------------------------- bad input


@pytest.mark.parametrize("name", sorted(PROFILES))
def test_bad_profile_inputs(name):
    with pytest.raises(ValueError, match="duration_s.*0.0"):
        make_profile(name, 0.0, 1.0, 0.0)
    with pytest.raises(ValueError, match="duration_s.*-1.0"):
        make_profile(name, 0.0, 1.0, -1.0)
    with pytest.raises(ValueError, match="p0.*nan"):
        make_profile(name, float("nan"), 1.0, 1.0)
    with pytest.raises(ValueError, match="p1.*inf"):
        make_profile(name, 0.0, float("inf"), 1.0)
    prof = make_profile(name, 0.0, 1.0, 2.0)
    with pytest.raises(ValueError, match=r"t=2\.5.*\[0, 2\.0\]"):
        prof(np.array([1.0, 2.5]))
    with pytest.raises(ValueError, match=r"t=-0\.1"):
        prof(-0.1)
    with pytest.raises(ValueError, match="nan"):
        prof([0.5, float("nan")])


def test_bad_names_and_ratios():
    with pytest.raises(ValueError, match="'trapezoid'.*cycloid.*double_s.*quintic"):
        make_profile("trapezoid", 0.0, 1.0, 1.0)
    with pytest.raises(ValueError, match="b must be in .*0.6"):
        DoubleS(0.0, 1.0, 1.0, b=0.6)
    with pytest.raises(ValueError, match="c must be in .*0.0"):
        DoubleS(0.0, 1.0, 1.0, c=0.0)
    with pytest.raises(ValueError, match="v1.*nan"):
        Quintic(0.0, 1.0, 1.0, v1=float("nan"))


def test_bad_limits():
    with pytest.raises(ValueError, match="v_max.*-1.0"):
        DoubleS.from_limits(0.0, 1.0, -1.0, 1.0, 1.0)
    with pytest.raises(ValueError, match="a_max.*0.0"):
        DoubleS.from_limits(0.0, 1.0, 1.0, 0.0, 1.0)
    with pytest.raises(ValueError, match="j_max.*inf"):
        DoubleS.from_limits(0.0, 1.0, 1.0, 1.0, float("inf"))
    with pytest.raises(ValueError, match=r"\|v0\|=1.5 exceeds v_max=1.0"):
        DoubleS.from_limits(0.0, 1.0, 1.0, 1.0, 1.0, v0=-1.5)
    with pytest.raises(ValueError, match=r"\|v1\|=2.0 exceeds v_max=1.0"):
        DoubleS.from_limits(0.0, 1.0, 1.0, 1.0, 1.0, v1=2.0)
    with pytest.raises(ValueError, match=r"0\.01 is too short.*v0=1\.0.*v1=0\.0"):
        DoubleS.from_limits(0.0, 0.01, 1.0, 1.0, 1.0, v0=1.0)
    with pytest.raises(ValueError, match=r"too short.*v0=-1\.0"):
        DoubleS.from_limits(0.0, -0.01, 1.0, 1.0, 1.0, v0=-1.0)
