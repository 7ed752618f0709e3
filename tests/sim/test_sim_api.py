"""Simulator API: determinism, snapshots, rendering, closing, bad input, sensors, obstacles."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ucpr_gym.geometry import Box, Cylinder, Sphere
from ucpr_gym.model.workspace import static_tensions
from ucpr_gym.params import default_robot
from ucpr_gym.sim import RenderParams, SensorParams, SimParams, UcprSim
from ucpr_gym.sim.actuators import SetpointBank, WinchBank


def _drive(sim: UcprSim, k: int) -> None:
    """A fixed, non-trivial command sequence (winches and masts moving)."""
    base = np.array([0.52, 0.5, 0.48])
    cmd = base + 0.004 * np.sin(0.3 * k + np.arange(3))
    sim.step(
        cmd,
        (0.05 * math.sin(0.1 * k), 0.0, -0.02),
        (0.01, 0.0, 0.02 * math.cos(0.1 * k)),
        n_substeps=7,
    )


def _snapshot(sim: UcprSim) -> tuple[bytes, ...]:
    st = sim.state()
    return tuple(np.asarray(getattr(st, f)).tobytes() for f in st.__dataclass_fields__)


def test_two_instances_alternating_equal_single_bitwise():
    alone = UcprSim()
    alone.reset(p_m=(0.01, 0.02, 0.28))
    ref = []
    for k in range(60):
        _drive(alone, k)
        ref.append(_snapshot(alone))
    alone.close()
    a, b = UcprSim(), UcprSim()
    a.reset(p_m=(0.01, 0.02, 0.28))
    b.reset(p_m=(0.01, 0.02, 0.28))
    for k in range(60):
        _drive(a, k)
        _drive(b, k)
        assert _snapshot(a) == ref[k]
        assert _snapshot(b) == ref[k]
    a.close()
    b.close()


def test_save_restore_reproduces_bitwise():
    sim = UcprSim()
    sim.reset(p_m=(0.0, -0.03, 0.27))
    for k in range(10):
        _drive(sim, k)
    snap = sim.save_state()
    first = []
    for k in range(10, 40):
        _drive(sim, k)
        first.append(_snapshot(sim))
    sim.restore_state(snap)
    for k in range(10, 40):
        _drive(sim, k)
        assert _snapshot(sim) == first[k - 10]
    other = UcprSim()
    with pytest.raises(ValueError, match="snapshot"):
        other.restore_state(snap)
    other.close()
    sim.close()


def test_render_shapes_and_physics_unchanged_by_rendering():
    params = RenderParams(width_px=160, height_px=120)
    rs = UcprSim(
        obstacles=(Sphere((0.15, 0.0, 0.45), 0.04),), render_mode="rgb_array", render=params
    )
    plain = UcprSim(obstacles=(Sphere((0.15, 0.0, 0.45), 0.04),))
    for s in (rs, plain):
        s.reset(p_m=(0.02, 0.0, 0.3))
    img0 = rs.render()
    assert img0.shape == (120, 160, 3) and img0.dtype == np.uint8
    assert img0.std() > 5  # not a blank frame
    t = np.linspace(0, 2 * np.pi, 100)
    rs.set_reference_path(np.c_[0.1 * np.cos(t), 0.1 * np.sin(t), np.full(100, 0.25)])
    img1 = rs.render()
    green = (img1[..., 1] > 150) & (img1[..., 0] < 60)
    assert green.sum() > 20 and (img1 != img0).any()
    for k in range(20):
        _drive(rs, k)
        _drive(plain, k)
        if k % 5 == 0:
            rs.render()
        assert _snapshot(rs) == _snapshot(plain)
    with pytest.raises(RuntimeError, match="render_mode"):
        plain.render()
    with pytest.raises(ValueError, match="render_mode"):
        UcprSim(render_mode="rgb")
    rs.close()
    plain.close()


def test_close_twice_and_use_after_close():
    sim = UcprSim()
    sim.close()
    sim.close()
    assert sim.closed
    for call in (lambda: sim.step((0.5, 0.5, 0.5)), sim.state, sim.reset, sim.save_state):
        with pytest.raises(RuntimeError, match="closed"):
            call()


@pytest.mark.parametrize(
    "cmd",
    [
        (math.nan, 0.5, 0.5),
        (0.5, math.inf, 0.5),
        (0.5, 0.5, 0.0),
        (0.5, -0.1, 0.5),
        (0.5, 0.5),
        "abc",
    ],
)
def test_bad_length_commands_raise_and_change_nothing(cmd):
    with UcprSim() as sim:
        before = _snapshot(sim)
        with pytest.raises(ValueError, match="length_cmd_m"):
            sim.step(cmd)
        assert _snapshot(sim) == before


def test_bad_mast_targets_and_other_input_raise():
    with UcprSim() as sim:
        l0 = sim.state().rest_length_m
        before = _snapshot(sim)
        with pytest.raises(ValueError, match=r"mast_angle_rad\[1\].*travel"):
            sim.step(l0, mast_angle_rad=(0.0, 0.6, 0.0))
        with pytest.raises(ValueError, match=r"mast_height_m\[0\].*travel"):
            sim.step(l0, mast_height_m=(-0.3, 0.0, 0.0))
        with pytest.raises(ValueError, match="finite"):
            sim.step(l0, mast_height_m=(math.nan, 0.0, 0.0))
        with pytest.raises(ValueError, match="n_substeps"):
            sim.step(l0, n_substeps=0)
        with pytest.raises(ValueError, match="shape"):
            sim.step_sequence(np.ones((4, 2)))
        with pytest.raises(ValueError, match="finite and > 0"):
            sim.step_sequence(np.array([[0.5, 0.5, 0.5], [0.5, -1.0, 0.5]]))
        assert _snapshot(sim) == before
        with pytest.raises(ValueError, match="cannot be held"):
            sim.reset(p_m=(0.0, 0.0, 0.9))  # above the pulleys
        with pytest.raises(ValueError, match="travel"):
            sim.reset(mast_angle_rad=(1.0, 0.0, 0.0))
    with pytest.raises(ValueError, match="physics_dt_s"):
        SimParams(physics_dt_s=-1.0)
    with pytest.raises(ValueError, match="multiple"):
        SimParams().substeps(0.0125)
    assert SimParams().substeps(0.02) == 20
    with pytest.raises(ValueError, match="tension_noise_n"):
        SensorParams(tension_noise_n=-0.1)


def test_sensors_noise_from_generator_and_ideal_mode():
    with UcprSim() as sim:
        st = sim.state()
        r1 = sim.read_sensors(np.random.default_rng(7))
        r2 = sim.read_sensors(np.random.default_rng(7))
        r3 = sim.read_sensors(np.random.default_rng(8))
        assert np.array_equal(r1.tension_n, r2.tension_n) and np.array_equal(r1.p_m, r2.p_m)
        assert not np.array_equal(r1.tension_n, r3.tension_n)
        with pytest.raises(ValueError, match="Generator"):
            sim.read_sensors(None)
        rng = np.random.default_rng(0)
        err = np.array([sim.read_sensors(rng).p_m - st.p_m for _ in range(2000)])
        assert abs(err.std() / sim.sensors.position_noise_m - 1) < 0.05
    with UcprSim(sensors=SensorParams.ideal()) as sim:
        st = sim.state()
        r = sim.read_sensors()
        assert np.array_equal(r.tension_n, st.tension_n) and np.array_equal(r.p_m, st.p_m)
        assert np.array_equal(r.mast_angle_rad, st.mast_angle_rad)


def test_randomised_parameters_reset_to_their_own_equilibrium():
    nominal = default_robot()
    with UcprSim() as sim:
        for scale in (0.8, 1.25):
            robot = nominal.replace(
                end_effector_mass_kg=nominal.end_effector_mass_kg * scale,
                cable=type(nominal.cable)(
                    **{**nominal.cable.__dict__, "stiffness_ea_n": 6e4 * scale}
                ),
            )
            st = sim.reset(p_m=(0.02, 0.01, 0.26), robot=robot)
            sim.step(st.rest_length_m, n_substeps=500)
            st2 = sim.state()
            assert np.linalg.norm(st2.p_m - st.p_m) < 1e-9
            assert np.allclose(st2.tension_n, static_tensions(robot, st2.q), rtol=1e-7)
        # a different geometry rebuilds the body
        wide = nominal.replace(base_radius_m=0.6)
        st = sim.reset(p_m=(0.0, 0.0, 0.3), robot=wide)
        assert np.isclose(st.pulley_m[0, 0], 0.6)
        assert np.allclose(sim.pulley_positions_bullet(), st.pulley_m, atol=1e-6)


def test_obstacle_clearance_matches_ray_test_and_no_contacts():
    robot = default_robot()
    sphere = Sphere((0.2, 0.0, 0.45), 0.03)  # on cable 1 (mast at +x)
    box = Box((-0.12, 0.2, 0.45), (0.02, 0.02, 0.02), yaw_rad=0.3)  # on cable 2
    cyl = Cylinder((0.0, -0.4, 0.2), 0.03, 0.1)  # away from every cable
    with UcprSim(obstacles=(sphere, box, cyl)) as sim:
        sim.reset(p_m=(0.0, 0.0, 0.3))
        cl = sim.clearance()
        assert cl.distance_m.shape == (3, 3)
        assert cl.colliding.tolist() == [True, True, False]
        assert np.array_equal(sim.ray_hits(), cl.colliding)
        assert cl.min_distance_m[2] > 0.05
        sim.step(sim.state().rest_length_m, n_substeps=50)
        assert sim.client.getContactPoints() == ()
        # nudge the obstacles off the cables: clear, and the ray test agrees
        sim.set_obstacles((Sphere((0.2, 0.0, 0.55), 0.03),))
        cl = sim.clearance()
        assert not cl.colliding.any() and not sim.ray_hits().any()
        assert 0 < cl.min_distance_m[0] < 0.1
    with UcprSim(robot) as sim:
        assert np.all(np.isinf(sim.clearance().min_distance_m))


def test_winch_first_order_lag_and_limits():
    dt = 1e-3
    w = WinchBank(rate_max_m_s=0.25, accel_max_m_s2=2.5, lag_s=0.02, dt_s=dt)
    w.reset([0.5, 0.5, 0.5])
    # a small step: pure first-order lag (no limit active)
    out = [w.advance(0.5001, 0.5, 0.5)[0] for _ in range(20)]
    frac = (out[-1] - 0.5) / 1e-4
    assert abs(frac - (1 - (1 - dt / 0.02) ** 20)) < 0.05  # ~63 % after one τ
    # a big step: rate and acceleration limits hold
    w.reset([0.5, 0.5, 0.5])
    prev_v, v_max, a_max = 0.0, 0.0, 0.0
    for _ in range(2000):
        w.advance(0.8, 0.2, 0.5)
        v = w.v_m_s[0]
        v_max, a_max = max(v_max, abs(v)), max(a_max, abs(v - prev_v) / dt)
        prev_v = v
    assert v_max <= 0.25 + 1e-12 and a_max <= 2.5 + 1e-9
    assert abs(w.l0_m[0] - 0.8) < 1e-4 and abs(w.l0_m[1] - 0.2) < 1e-4


def test_mast_setpoints_do_not_overshoot():
    sp = SetpointBank([0.5], [2.0], 1e-3)
    sp.reset([0.0])
    sp.set_target([0.3])
    trace = []
    for _ in range(2000):
        sp.advance()
        trace.append(sp.pos[0])
    assert max(trace) <= 0.3 and trace[-1] == 0.3 and not sp.moving
    assert max(np.diff(trace)) <= 0.5e-3 + 1e-12


def test_many_instances_release_their_servers():
    import gc
    import resource

    from ucpr_gym.sim._pybullet import pybullet

    def connected() -> list[int]:
        return [i for i in range(64) if pybullet.isConnected(i)]

    before = connected()
    rss0 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    for _ in range(40):
        sim = UcprSim()
        sim.step(sim.state().rest_length_m, n_substeps=5)
        assert len(connected()) == len(before) + 1
        sim.close()
        assert connected() == before  # close() releases the server at once
    growth_mb = (resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - rss0) / 1024
    assert growth_mb < 100  # nor does a closed instance keep its memory
    dropped = [UcprSim() for _ in range(10)]
    assert len(connected()) == len(before) + 10
    del dropped, sim  # dropped without close(): released by the garbage collector
    gc.collect()
    assert connected() == before  # no server is left behind


def test_only_the_sim_package_imports_pybullet():
    from pathlib import Path

    import ucpr_gym

    root = Path(ucpr_gym.__file__).parent
    offenders = [
        str(p.relative_to(root))
        for p in root.rglob("*.py")
        if p.parent.name != "sim"
        and any(
            line.lstrip().startswith(("import pybullet", "from pybullet"))
            for line in p.read_text(encoding="utf-8").splitlines()
        )
    ]
    assert offenders == []


def test_sensor_noise_of_n_readings_draws_what_n_readings_draw_one_by_one():
    from ucpr_gym.sim.sensors import read_sensors, sensor_noise

    with UcprSim() as sim:
        st = sim.state()
        one = np.random.default_rng(3)
        readings = [read_sensors(st, sim.sensors, one) for _ in range(7)]
        batch = np.random.default_rng(3)
        noise = sensor_noise(sim.sensors, batch, 7)
        assert one.bit_generator.state == batch.bit_generator.state
        for r, z in zip(readings, noise, strict=True):
            b = read_sensors(st, sim.sensors, None, z)
            for name in ("tension_n", "p_m", "mast_angle_rad", "mast_height_m"):
                np.testing.assert_array_equal(getattr(r, name), getattr(b, name))
        assert np.all(noise.std(axis=0) > 0)


def test_control_state_equals_the_fields_of_the_full_state():
    with UcprSim() as sim:
        sim.reset(p_m=(0.02, -0.01, 0.28), mast_angle_rad=(0.1, -0.05, 0.0))
        sim.step(sim.state().rest_length_m * 0.999, (0.2, 0.0, -0.1), (0.05, 0.0, 0.0), 37)
        full, part = sim.state(), sim.control_state()
        assert part.time_s == full.time_s > 0
        for name in ("p_m", "pulley_m", "tension_n", "mast_angle_rad", "mast_height_m"):
            np.testing.assert_array_equal(getattr(part, name), getattr(full, name))
        assert np.any(full.mast_angle_rad != 0.0) and np.all(full.tension_n > 0)
