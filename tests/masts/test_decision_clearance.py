"""The clearance of a decision's control steps: the bound against the exact distances, and
:meth:`DecisionClearance.resolve` against computing every step."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import ucpr_gym  # noqa: F401 - registers the ids
from ucpr_gym.envs.rewards import clearance as clearance_term
from ucpr_gym.geometry import Box, Cylinder, Sphere, segment_distances
from ucpr_gym.masts import decision_clearance
from ucpr_gym.masts.decision_clearance import ALLOWANCE_M, DecisionClearance

SAFE_M = 0.03


def random_scene(rng: np.random.Generator) -> list:
    out = []
    for _ in range(int(rng.integers(1, 4))):
        c = rng.uniform(-0.25, 0.25, 3)
        kind = int(rng.integers(3))
        if kind == 0:
            out.append(Box(c, rng.uniform(0.02, 0.08, 3), float(rng.uniform(-3, 3))))
        elif kind == 1:
            out.append(Cylinder(c, float(rng.uniform(0.02, 0.08)), float(rng.uniform(0.1, 0.3))))
        else:
            out.append(Sphere(c, float(rng.uniform(0.02, 0.08))))
    return out


def random_walk(rng: np.random.Generator, n: int) -> tuple[np.ndarray, np.ndarray]:
    """End-effector positions (n, 3) and pulleys (n, 3, 3) moving a few mm per step."""
    p = np.cumsum(rng.normal(0, 0.004, (n, 3)), axis=0) + [0.0, 0.0, 0.3]
    ang = np.array([0.0, 2.1, 4.2]) + np.cumsum(rng.normal(0, 0.01, (n, 3)), axis=0)
    pulley = np.stack([0.5 * np.cos(ang), 0.5 * np.sin(ang), 0.7 + 0.0 * ang], axis=-1)
    return p, pulley


def _exact(p, pulley, offsets, obstacles) -> np.ndarray:
    """Per cable (3,) clearance as the simulator computes it."""
    return segment_distances(p + offsets, pulley, obstacles).min(axis=1)


def test_bound_is_below_every_exact_clearance_and_close_to_it():
    rng = np.random.default_rng(21)
    offsets = np.array([[0.05, 0.0, 0.0], [-0.02, 0.04, 0.0], [-0.02, -0.04, 0.0]])
    slack_m, lows = [], []
    for _ in range(40):
        obstacles = random_scene(rng)
        p, pulley = random_walk(rng, 25)
        lazy = DecisionClearance(SAFE_M)
        lazy.computed(p[0], pulley[0], _exact(p[0], pulley[0], offsets, obstacles))
        for k in range(1, 25):
            low = lazy.bound(p[k], pulley[k])
            lows.append(low)
            exact = _exact(p[k], pulley[k], offsets, obstacles)
            assert np.all(low <= exact)
            moved = np.maximum(
                np.linalg.norm(p[k] - p[0]), np.linalg.norm(pulley[k] - pulley[0], axis=1)
            )
            slack_m.append(exact - low - 2 * moved)
    # the bound is never looser than twice the end points' motion (the triangle inequality)
    assert np.max(slack_m) <= ALLOWANCE_M + 1e-6
    assert np.mean(np.array(lows) > 0.0) > 0.3  # and it often proves a cable clear


def test_bound_before_any_computed_clearance_defers_nothing():
    low = DecisionClearance(SAFE_M).bound(np.zeros(3), np.ones((3, 3)))
    assert np.all(low == -np.inf)


def test_batched_segment_distances_equal_the_per_step_ones_bit_for_bit():
    """What resolve relies on: a row's distance does not depend on the rows batched with it."""
    rng = np.random.default_rng(22)
    for _ in range(30):
        obstacles = random_scene(rng)
        b, a = rng.uniform(-0.3, 0.3, (12, 3, 3)), rng.uniform(-0.5, 0.5, (12, 3, 3))
        rows = segment_distances(b.reshape(-1, 3), a.reshape(-1, 3), obstacles)
        for s in range(12):
            np.testing.assert_array_equal(
                rows[3 * s : 3 * s + 3], segment_distances(b[s], a[s], obstacles)
            )


@pytest.mark.parametrize("seed", range(10))
def test_resolve_gives_the_minimum_and_the_reward_terms_of_computing_every_step(seed):
    rng = np.random.default_rng(100 + seed)
    offsets = np.array([[0.05, 0.0, 0.0], [-0.02, 0.04, 0.0], [-0.02, -0.04, 0.0]])
    p, pulley = random_walk(rng, 26)
    # a sphere next to cable 0 half-way along the decision (closer than the safe distance
    # for some seeds, touching for others) and the random scene
    mid = 0.5 * (p[13] + offsets[0] + pulley[13, 0])
    gap = rng.uniform(-0.01, 0.1)
    obstacles = [Sphere(tuple(mid + [0.0, 0.0, 0.04 + gap]), 0.04), *random_scene(rng)]
    exact = [_exact(p[k], pulley[k], offsets, obstacles) for k in range(26)]
    lazy = DecisionClearance(SAFE_M)
    lazy.computed(p[0], pulley[0], exact[0])
    known, bounds, segments = [], [], []
    for k in range(1, 26):
        low = lazy.bound(p[k], pulley[k]) if k < 25 else np.full(3, -np.inf)
        if low.min() > 0.0:
            known.append(None)
        else:  # as the env: computed now, the reference of the next bounds
            known.append(exact[k])
            lazy.computed(p[k], pulley[k], exact[k])
        bounds.append(low)
        segments.append((p[k] + offsets, pulley[k]))
    scored, low = lazy.resolve(known, bounds, segments, obstacles)
    per_step = [float(e.min()) for e in exact[1:]]
    assert low == min(per_step)
    for got, want in zip(scored, per_step, strict=True):
        assert got == want or (got >= SAFE_M and want >= SAFE_M)
        assert clearance_term(got, SAFE_M) == clearance_term(want, SAFE_M)


def test_resolve_computes_only_what_it_must(monkeypatch):
    """Far from every obstacle and not below the decision's computed minimum, nothing is
    computed; below the safe distance a deferred cable is."""
    calls = []
    real = decision_clearance.segment_distances

    def counting(b, a, obstacles):
        calls.append(len(b))
        return real(b, a, obstacles)

    monkeypatch.setattr(decision_clearance, "segment_distances", counting)
    obstacles = [Sphere((0.0, 0.0, 0.0), 0.05)]
    b, a = np.array([[0.2, 0.0, 0.1]] * 3), np.array([[0.5, 0.0, 0.6]] * 3)
    lazy = DecisionClearance(SAFE_M)
    far = np.array([0.5, 0.5, 0.5])
    scored, low = lazy.resolve([None, far], [far, far], [(b, a), (b, a)], obstacles)
    assert calls == [] and low == 0.5 and scored == [0.5, 0.5]
    near = np.array([0.01, 0.5, 0.5])  # cable 0 may be closer than the safe distance
    scored, low = lazy.resolve([None, far], [near, far], [(b, a), (b, a)], obstacles)
    want = float(segment_distances(b[:1], a[:1], obstacles)[0, 0])
    assert calls == [1] and scored[0] == min(want, 0.5) and low == min(want, 0.5)


def test_a_decision_defers_most_clearances_far_from_the_obstacles():
    """In the env: with the obstacle far away, the control steps before the last are not
    computed one by one (the speed-up is real), and info's minimum is still exact."""
    env = gym.make("UCPR-Masts-v1", randomization=False).unwrapped
    far = [{"type": "sphere", "center_m": [0.0, 0.0, -0.3], "radius_m": 0.02}]
    env.reset(seed=0, options={"obstacles": far})
    computed = []
    real = env._sim.clearance

    def counting(state=None):
        computed.append(env._k)
        return real(state)

    env._sim.clearance = counting
    _, _, _, _, info = env.step(np.zeros(6, dtype=np.float32))
    env._sim.clearance = real
    assert computed == [env.steps_per_decision]  # only the decision's last step
    assert info["min_clearance_m"] > SAFE_M
    env.close()
