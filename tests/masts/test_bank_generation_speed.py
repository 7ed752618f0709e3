"""The cheaper bank generation yields the same layouts: the compiled capped clearance equals
numpy's bit for bit, and regenerated seeds equal the packaged bank's rows array for array."""

from __future__ import annotations

import numpy as np
import pytest

from ucpr_gym.geometry import Box, Cylinder, Sphere
from ucpr_gym.laws.setpoints import setpoint_step
from ucpr_gym.masts import clearance_kernel, route_kernel
from ucpr_gym.masts import route as mast_route
from ucpr_gym.masts.clearance import capped_search, segment_clearance
from ucpr_gym.masts.planner import plan_rollout, rollout_margins
from ucpr_gym.masts.scenario_bank import SPLIT_SEEDS, ScenarioBank, generate_layout, make_generator

OBSTACLES = [
    Box((0.1, 0.05, 0.15), (0.05, 0.07, 0.15), 0.4),
    Cylinder((-0.1, 0.0, 0.12), 0.04, 0.24),
    Sphere((0.0, 0.2, 0.3), 0.05),
]


def _segments(n: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    a = np.column_stack([rng.uniform(-0.4, 0.4, (n, 2)), rng.uniform(0.0, 0.3, n)])
    b = np.column_stack([rng.uniform(-0.6, 0.6, (n, 2)), rng.uniform(0.2, 0.8, n)])
    return a, b


@pytest.mark.skipif(not clearance_kernel.AVAILABLE, reason="needs numba")
@pytest.mark.parametrize("iterations", [16, 32])
@pytest.mark.parametrize("cap", [0.015, 0.04, 0.1])
def test_compiled_capped_clearance_equals_numpy_bit_for_bit(monkeypatch, iterations, cap):
    a, b = _segments(20_000, iterations)
    fast = segment_clearance(a, b, OBSTACLES, iterations, cap_m=cap)
    monkeypatch.setattr(clearance_kernel, "AVAILABLE", False)
    slow = segment_clearance(a, b, OBSTACLES, iterations, cap_m=cap)
    assert fast.tobytes() == slow.tobytes()
    assert np.any(slow < cap) and np.any(slow == cap) and np.any(slow == 0.0)


def test_numpy_capped_clearance_is_the_capped_search(monkeypatch):
    """Without numba: the bound only skips segments the search would put at the cap."""
    monkeypatch.setattr(clearance_kernel, "AVAILABLE", False)
    a, b = _segments(5_000, 7)
    for k, o in enumerate(OBSTACLES):
        capped = segment_clearance(a, b, [o], 16, cap_m=0.05)[:, 0]
        searched = capped_search(a, b - a, o, 16, 0.05)
        np.testing.assert_array_equal(capped, searched, err_msg=f"obstacle {k}")


def _bank_rows(bank: ScenarioBank, level: int, split: str, count: int) -> list[int]:
    s = list(SPLIT_SEEDS).index(split)
    return list(np.flatnonzero((bank.level == level) & (bank.split == s))[:count])


@pytest.mark.slow
@pytest.mark.parametrize("level", [1, 2, 3])
def test_regenerated_seeds_equal_the_packaged_bank(level):
    """The first train and test seeds of every level, regenerated with today's code, give the
    packaged rows exactly (obstacles, margins, plan), and seeds missing from the bank (every
    try rejected) give no layout."""
    bank = ScenarioBank.load()
    gen = make_generator()
    for split in SPLIT_SEEDS:
        rows = _bank_rows(bank, level, split, 2)
        first = SPLIT_SEEDS[split]
        seeds = range(first, int(bank.seed[rows[-1]]) + 1)
        stored = {int(bank.seed[j]): j for j in rows}
        for seed in seeds:
            row = generate_layout(gen, level, seed)
            if seed not in stored:
                assert row is None, (level, seed)
                continue
            j = stored[seed]
            assert np.asarray(row["obstacles"]).tobytes() == bank.obstacles[j].tobytes()
            margins = np.asarray(row["margins"], dtype=np.float32)
            assert margins.tobytes() == bank.margins[j].tobytes()
            plan = np.zeros_like(bank.plan[j])
            plan[: len(row["plan"])] = row["plan"]
            assert plan.tobytes() == bank.plan[j].tobytes()


def test_stopping_a_verifying_rollout_early_changes_no_decision():
    """The layouts a level-3 generation verifies: stopping the rollout at the first failing
    stretch accepts and rejects the same layouts, and an accepted one keeps its margins and
    rollout; the stretches' margins are those of the whole rollout, sample for sample."""
    gen = make_generator()
    seen = []
    verify = gen._verify

    def recording(obstacles, stop_early):
        seen.append(tuple(obstacles))
        return verify(obstacles, stop_early)

    gen._verify = recording
    for seed in range(3):
        generate_layout(gen, 3, seed)
    assert gen.stats.planner_rejections >= 2 and gen.stats.accepted == 3
    t_min = gen.robot.cable.tension_min_n + gen.tension_margin_n

    def accepted(v):
        return v[0] <= 0.0 and v[1] >= gen.accept_clearance_m and v[2] >= t_min

    stopped = 0
    for obstacles in seen:
        full, early = verify(obstacles, False), verify(obstacles, True)
        assert accepted(full) == accepted(early)
        stopped += early[3] is None and full[3] is not None
        if accepted(full):
            assert full[:3] == early[:3] and full[3].tobytes() == early[3].tobytes()
        if full[3] is not None:
            whole = rollout_margins(
                gen.robot, obstacles, gen.p_m, gen.a_m_s2, full[3], gen.clearance_cap_m
            )
            for lo in range(0, len(gen.p_m) - 100, 100):
                part = rollout_margins(
                    gen.robot,
                    obstacles,
                    gen.p_m[lo : lo + 100],
                    gen.a_m_s2[lo : lo + 100],
                    full[3][lo : lo + 100],
                    gen.clearance_cap_m,
                )
                for w, p in zip(whole, part, strict=True):
                    assert w[lo : lo + 100].tobytes() == p.tobytes()
    assert stopped >= 2


def _level3_layout():
    bank = ScenarioBank.load()
    return bank.layout(int(np.flatnonzero(bank.level == 3)[0]))


@pytest.mark.skipif(not route_kernel.AVAILABLE, reason="needs numba")
def test_compiled_programme_and_rollout_equal_numpy_bit_for_bit(monkeypatch):
    """The route planner's programme and its verifying rollout, compiled and in numpy (and
    with the obstacle-free programme cache cleared), are the same bytes."""
    gen = make_generator()
    layout = _level3_layout()
    fast = gen.planner(layout)
    fast_masts = plan_rollout(fast, fast.steps)
    monkeypatch.setattr(route_kernel, "AVAILABLE", False)
    monkeypatch.setattr(clearance_kernel, "AVAILABLE", False)
    mast_route._CLEAR_PROGRAMMES.clear()
    slow = gen.planner(layout)
    assert fast.q.tobytes() == slow.q.tobytes()
    assert plan_rollout(slow, slow.steps).tobytes() == fast_masts.tobytes()


@pytest.mark.skipif(not route_kernel.AVAILABLE, reason="needs numba")
def test_compiled_setpoint_run_is_the_setpoint_law():
    rng = np.random.default_rng(5)
    lim = make_generator().planner(()).limits
    for _ in range(50):
        pos, vel = rng.uniform(lim.low, lim.high), rng.uniform(-lim.rate, lim.rate)
        target = rng.choice([rng.uniform(lim.low, lim.high), pos])  # moving or on target
        out, p, v = route_kernel.setpoint_run(pos, vel, target, lim.rate, lim.accel, 0.1, 2, 60)
        for k in range(60):
            for _ in range(2):
                pos, vel = setpoint_step(pos, vel, target, lim.rate, lim.accel, 0.1)
            assert out[k].tobytes() == pos.tobytes()
        assert p.tobytes() == pos.tobytes() and v.tobytes() == vel.tobytes()
        assert np.array_equal(pos, target)  # 12 s cover the travel


def test_obstacle_free_programmes_are_shared_and_equal_fresh_ones():
    gen = make_generator()
    layout = _level3_layout()
    mast_route._CLEAR_PROGRAMMES.clear()
    first = gen.planner(layout).q
    assert len(mast_route._CLEAR_PROGRAMMES) >= 1  # a mast no obstacle comes near
    again = gen.planner(layout).q
    assert again.tobytes() == first.tobytes()
