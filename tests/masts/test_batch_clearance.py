"""The clearance of N robots in their own scenes: :class:`ObstacleRows` against
``segment_distances`` per scene, and :class:`BatchedDecisionClearance` against one
:class:`DecisionClearance` per robot."""

from __future__ import annotations

import numpy as np
import pytest

from tests.masts.test_decision_clearance import SAFE_M, random_scene, random_walk
from ucpr_gym.geometry import segment_distances
from ucpr_gym.masts import clearance_kernel
from ucpr_gym.masts.batch_clearance import BatchedDecisionClearance, ObstacleRows
from ucpr_gym.masts.decision_clearance import DecisionClearance

OFFSETS = np.array([[0.05, 0.0, 0.02], [-0.025, 0.043, 0.02], [-0.025, -0.043, 0.02]])


@pytest.mark.parametrize("compiled", [True, False])
def test_rows_equal_segment_distances_of_each_scene_bit_for_bit(compiled, monkeypatch):
    """Compiled (numba, where installed) and numpy alike."""
    if compiled and not clearance_kernel.AVAILABLE:
        pytest.skip("numba is not installed")
    monkeypatch.setattr(clearance_kernel, "AVAILABLE", compiled)
    rng = np.random.default_rng(0)
    n = 12
    scenes = [random_scene(rng) for _ in range(n)]
    scenes[3] = []  # an empty scene: inf
    rows = ObstacleRows(n, 3)
    for i, s in enumerate(scenes):
        rows.set_row(i, s)
    which = rng.integers(n, size=200)
    start = rng.uniform(-0.3, 0.3, (200, 3))
    end = rng.uniform(-0.6, 0.6, (200, 3))
    got = rows.distances(which, start, end)
    for q in range(200):
        scene = scenes[which[q]]
        want = segment_distances(start[q], end[q], scene).min() if scene else np.inf
        assert got[q] == want, q
    assert (got == 0).any() and np.isinf(got[which == 3]).all()
    rows.set_row(0, scenes[1])  # a scene replaced: its old obstacles are gone
    q = np.zeros(5, dtype=int)
    np.testing.assert_array_equal(
        rows.distances(q, start[:5], end[:5]),
        segment_distances(start[:5], end[:5], scenes[1]).min(axis=1),
    )
    with pytest.raises(ValueError, match="at most 3 obstacles"):
        rows.set_row(0, scenes[0] * 4)


def test_batched_bound_equals_each_robots_bound():
    rng = np.random.default_rng(1)
    n, steps = 5, 30
    walks = [random_walk(rng, steps) for _ in range(n)]
    single = [DecisionClearance(SAFE_M) for _ in range(n)]
    batch = BatchedDecisionClearance(n, SAFE_M)
    for t in range(steps):
        p = np.array([w[0][t] for w in walks])
        pulley = np.array([w[1][t] for w in walks])
        got = batch.bound(p, pulley)
        for i in range(n):
            np.testing.assert_array_equal(got[i], single[i].bound(p[i], pulley[i]))
        mask = rng.random(n) < 0.3
        d = rng.uniform(0.0, 0.2, (n, 3))
        batch.computed(mask, p, pulley, d)
        for i in np.flatnonzero(mask):
            single[i].computed(p[i], pulley[i], d[i])
        if t == 15:
            batch.reset(np.array([True, False, False, False, True]))
            single[0].reset()
            single[4].reset()


@pytest.mark.parametrize("seed", range(3))
def test_resolve_equals_each_robots_resolve(seed):
    """The deferred steps of a decision of N robots (some ended early) resolved at once give
    each robot's single-robot resolution."""
    rng = np.random.default_rng(seed)
    n, steps = 4, 25
    scenes = [random_scene(rng) for _ in range(n)]
    rows = ObstacleRows(n, 3)
    for i, s in enumerate(scenes):
        rows.set_row(i, s)
    walks = [random_walk(rng, steps + 1) for _ in range(n)]
    ran = np.ones((steps, n), dtype=bool)
    ran[10:, 2] = False  # robot 2's episode ended at step 9
    value, exact = np.zeros((steps, n, 3)), np.zeros((steps, n, 3), dtype=bool)
    b, a = np.zeros((steps, n, 3, 3)), np.zeros((steps, n, 3, 3))
    per_robot = []
    for i in range(n):
        lazy = DecisionClearance(SAFE_M)
        p0, pulley0 = walks[i][0][0], walks[i][1][0]
        lazy.computed(p0, pulley0, segment_distances(p0 + OFFSETS, pulley0, scenes[i]).min(1))
        known, bounds, segments = [], [], []
        for t in range(int(ran[:, i].sum())):
            p, pulley = walks[i][0][t + 1], walks[i][1][t + 1]
            low = lazy.bound(p, pulley)
            d = None
            if t % 7 == 6:  # some steps computed in the loop
                d = segment_distances(p + OFFSETS, pulley, scenes[i]).min(axis=1)
            known.append(d)
            bounds.append(low)
            segments.append((p + OFFSETS, pulley))
            value[t, i] = low if d is None else d
            exact[t, i] = d is not None
            b[t, i], a[t, i] = p + OFFSETS, pulley
        per_robot.append(lazy.resolve(known, bounds, segments, scenes[i]))
    clear, low = BatchedDecisionClearance(n, SAFE_M).resolve(value, exact, ran, (b, a), rows)
    for i, (want_clear, want_low) in enumerate(per_robot):
        assert low[i] == want_low
        np.testing.assert_array_equal(clear[: len(want_clear), i], want_clear)
