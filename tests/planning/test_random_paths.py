"""Seeded random loops: closed, reproducible, tension-feasible for every planner."""

from __future__ import annotations

import numpy as np
import pytest

from ucpr_gym.model.dynamics import inverse_dynamics
from ucpr_gym.model.kinematics import make_q
from ucpr_gym.planning.paths.random_paths import RandomPathSpec, _arc, random_path
from ucpr_gym.planning.paths.reference import METHODS, Reference
from ucpr_gym.planning.paths.segments import ArcSegment


def test_arc_construction_hits_both_ends(rng):
    for _ in range(50):
        a, b = rng.normal(size=3) * 0.1, rng.normal(size=3) * 0.1
        arc = _arc(a, b, rng, 0.01)
        p = arc.evaluate(np.array([0.0, arc.duration_s]))[0]
        np.testing.assert_allclose(p, [a, b], atol=1e-12)
        assert np.pi / 3 - 1e-9 <= arc.angle_rad <= np.pi + 1e-9


@pytest.mark.parametrize("seed", range(8))
def test_random_loops_are_closed_and_feasible(robot, seed):
    path = random_path(robot, np.random.default_rng(seed), speed=2.0)
    assert path.closed and 3 <= len(path.segments) <= 6
    for method in METHODS:
        ref = Reference(path, method, 2.0)
        t = ref.times(0.02)
        p, _, a, _ = ref.sample(t)
        res = inverse_dynamics(robot, make_q(p), make_q(a))  # raises if infeasible
        assert res.margin_n.min() >= 2.0 - 1e-6


def test_same_seed_same_loop_and_arcs_appear(robot):
    a = random_path(robot, np.random.default_rng(3))
    b = random_path(robot, np.random.default_rng(3))
    c = random_path(robot, np.random.default_rng(4))
    assert a == b and a != c
    kinds = {
        type(s) for k in range(10) for s in random_path(robot, np.random.default_rng(k)).segments
    }
    assert ArcSegment in kinds


def test_impossible_spec_raises(robot):
    far = RandomPathSpec(center_m=(0.6, 0.0, 0.25), radius_m=0.05)  # outside the anchor triangle
    with pytest.raises(ValueError, match="no tension-feasible random loop"):
        random_path(robot, np.random.default_rng(0), spec=far, max_tries=5)
    with pytest.raises(ValueError, match="n_segments"):
        RandomPathSpec(n_segments=(1, 3))
    with pytest.raises(ValueError, match="speed must be a finite number > 0"):
        random_path(robot, np.random.default_rng(0), speed=-1)


def test_fixed_duration(robot):
    path = random_path(robot, np.random.default_rng(5), speed=4.0, duration_s=80.0)
    assert path.duration_s == pytest.approx(80.0)
