"""The whole-loop mast planner (MastRoutePlanner): reach law, programme and decisions."""

from __future__ import annotations

import numpy as np
import pytest

from ucpr_gym.geometry import Box
from ucpr_gym.laws.mast_limits import MastLimits
from ucpr_gym.laws.setpoints import setpoint_step
from ucpr_gym.masts.planner import plan_rollout, rollout_margins
from ucpr_gym.masts.route import MastRoutePlanner, ramp_reach
from ucpr_gym.masts.scenario_bank import reference_samples
from ucpr_gym.params import default_robot


@pytest.fixture(scope="module")
def reference():
    return reference_samples(speed=4.0, control_hz=50, path="paper", planner="quintic")


def test_ramp_reach_is_what_the_set_point_law_covers_from_rest():
    """Towards a far target the set-point law accelerates then cruises: ramp_reach."""
    lim = MastLimits.from_params(default_robot())
    dt = 1e-4
    pos, vel = np.zeros(6), np.zeros(6)
    for _ in range(round(0.5 / dt)):
        pos, vel = setpoint_step(pos, vel, np.full(6, 10.0), lim.rate, lim.accel, dt)
    np.testing.assert_allclose(pos, ramp_reach(0.5, lim.rate, lim.accel), rtol=2e-3)
    # within the acceleration phase: a t^2 / 2
    np.testing.assert_allclose(ramp_reach(0.01, lim.rate, lim.accel), 0.5 * lim.accel * 1e-4)


def test_without_obstacles_the_masts_stay_nominal(reference):
    p, acc, dt = reference
    pl = MastRoutePlanner(default_robot(), [], p, acc, dt)
    zero = int(np.flatnonzero((pl.moves == 0).all(-1))[0])
    a0, h0 = int(np.argmin(abs(pl.angles))), int(np.argmin(abs(pl.heights)))
    assert np.all(pl.q[:, :, a0, h0, zero] == pl.q[:, :, a0, h0].min(-1))
    assert np.all(plan_rollout(pl, pl.steps) == 0.0)


def test_moves_stay_within_what_the_limits_reach_in_a_decision(reference):
    p, acc, dt = reference
    pl = MastRoutePlanner(default_robot(), [], p, acc, dt)
    reach = ramp_reach(pl.steps * dt, pl.limits.rate, pl.limits.accel)
    da = np.abs(pl.moves[:, 0]).max() * (pl.angles[1] - pl.angles[0])
    dh = np.abs(pl.moves[:, 1]).max() * (pl.heights[1] - pl.heights[0])
    assert 0 < da <= reach[0] and 0 < dh <= reach[3]


def test_it_clears_an_obstacle_the_fixed_masts_hit(reference):
    """A pillar under cable 1 on the reference: the fixed masts hit it, the plan clears it."""
    p, acc, dt = reference
    robot = default_robot()
    zero = np.zeros((len(p), 6))
    # a thin pillar under the first cable's midpoint at t = 8 s
    from ucpr_gym.masts.mast_model import pulleys
    from ucpr_gym.model.kinematics import attachment_offsets

    k = 400
    b = p[k] + attachment_offsets(robot)[0]
    mid = 0.5 * (b + pulleys(robot, np.zeros(6))[0])
    pillar = Box((mid[0], mid[1], (mid[2] + 0.03) / 2), (0.03, 0.03, (mid[2] + 0.03) / 2))
    nominal, _ = rollout_margins(robot, [pillar], p, acc, zero)
    assert nominal.min() == 0.0
    pl = MastRoutePlanner(robot, [pillar], p, acc, dt)
    masts = plan_rollout(pl, pl.steps)
    clear, tension = rollout_margins(robot, [pillar], p, acc, masts)
    assert clear.min() > 0.01
    assert tension.min() > robot.cable.tension_min_n


def test_the_tension_grid_cache_changes_nothing(reference):
    """A programme built with the per-reference tension grids cached equals a fresh one."""
    import ucpr_gym.masts.route as route

    p, acc, dt = reference
    pillar = Box((0.25, 0.05, 0.14), (0.03, 0.04, 0.14), 0.3)
    route._DEFICITS.clear()
    fresh = MastRoutePlanner(default_robot(), [pillar], p, acc, dt).q
    assert len(route._DEFICITS) == 3
    cached = MastRoutePlanner(default_robot(), [pillar], p, acc, dt).q
    np.testing.assert_array_equal(fresh, cached)
    other = MastRoutePlanner(default_robot(), [pillar], p, acc, dt, tension_margin_n=3.0)
    assert len(route._DEFICITS) == 6 and not np.array_equal(other.q, fresh)


@pytest.mark.parametrize("floor", [-1.0, 7.0])
def test_a_tension_floor_outside_zero_to_the_margin_is_refused(reference, floor):
    p, acc, dt = reference
    with pytest.raises(ValueError, match="tension_floor_n must be in"):
        MastRoutePlanner(default_robot(), [], p, acc, dt, tension_floor_n=floor)


def test_a_higher_tension_floor_keeps_more_tension(reference):
    """Where the plan without a floor leaves a cable close to T_min, a floor keeps more."""
    p, acc, dt = reference
    robot = default_robot()
    # a layout whose plan without a floor drops a tension to about 2 N
    layout = [Box((-0.15855, -0.20238, 0.20324), (0.03004, 0.04248, 0.20324), -0.28526)]
    low = MastRoutePlanner(robot, layout, p, acc, dt, tension_floor_n=0.0)
    high = MastRoutePlanner(robot, layout, p, acc, dt, tension_floor_n=6.0)
    t_low = rollout_margins(robot, layout, p, acc, plan_rollout(low, low.steps))[1].min()
    t_high = rollout_margins(robot, layout, p, acc, plan_rollout(high, high.steps))[1].min()
    assert t_high >= t_low
