"""Per-episode domain randomisation: seeded, within its ranges, off means nominal, validated."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from ucpr_gym.envs.randomization import Randomization
from ucpr_gym.settings import SensorParams


def _draw(rand: Randomization, robot, seed: int):
    return rand.sample(robot, SensorParams(), np.random.default_rng(seed))


def _flat(domain) -> np.ndarray:
    s = domain.sensors
    return np.concatenate(
        [
            [
                domain.robot.end_effector_mass_kg,
                domain.robot.cable.stiffness_ea_n,
                domain.robot.cable.damping_n_s_m,
                domain.robot.winch.lag_s,
            ],
            [getattr(s, f.name) for f in dataclasses.fields(s)],
            domain.mast_angle_offset_rad,
            domain.mast_height_offset_m,
            domain.vibration_amplitude_m,
            domain.vibration_freq_hz,
            domain.vibration_phase_rad,
        ]
    )


def test_same_seed_same_domain_other_seed_other_domain(robot):
    rand = Randomization()
    a, b, c = _draw(rand, robot, 5), _draw(rand, robot, 5), _draw(rand, robot, 6)
    np.testing.assert_array_equal(_flat(a), _flat(b))
    assert a.robot == b.robot and a.sensors == b.sensors
    assert np.all(_flat(a) != _flat(c))  # every drawn quantity changes with the seed


def test_draws_respect_and_fill_their_ranges(robot):
    rand = Randomization()
    nominal_sensors = SensorParams()
    draws = [_draw(rand, robot, seed) for seed in range(300)]

    def check(values, lo, hi):
        values = np.asarray(values)
        assert values.min() >= lo and values.max() <= hi
        # uniform on [lo, hi]: 300 draws come within 3 % of both ends (fails w.p. ~1e-4)
        assert values.min() < lo + 0.03 * (hi - lo) and values.max() > hi - 0.03 * (hi - lo)

    r, c, w = robot, robot.cable, robot.winch
    check(
        [d.robot.end_effector_mass_kg / r.end_effector_mass_kg for d in draws], *rand.payload_scale
    )
    check([d.robot.cable.stiffness_ea_n / c.stiffness_ea_n for d in draws], *rand.stiffness_scale)
    check([d.robot.cable.damping_n_s_m / c.damping_n_s_m for d in draws], *rand.damping_scale)
    check([d.robot.winch.lag_s / w.lag_s for d in draws], *rand.winch_lag_scale)
    noise = np.array(
        [
            [
                getattr(d.sensors, f.name) / getattr(nominal_sensors, f.name)
                for f in dataclasses.fields(nominal_sensors)
            ]
            for d in draws
        ]
    )
    np.testing.assert_allclose(noise, noise[:, :1].repeat(noise.shape[1], 1), rtol=1e-12)
    check(noise[:, 0], *rand.sensor_noise_scale)  # one factor scales every channel
    check([d.mast_angle_offset_rad for d in draws], *rand.mast_angle_offset_rad)
    check([d.mast_height_offset_m for d in draws], *rand.mast_height_offset_m)
    check([d.vibration_amplitude_m for d in draws], *rand.vibration_amplitude_m)
    check([d.vibration_freq_hz for d in draws], *rand.vibration_freq_hz)
    check([d.vibration_phase_rad for d in draws], 0.0, 2 * np.pi)
    # what is not randomised stays nominal
    for d in draws[:5]:
        assert d.robot.mast == r.mast and d.robot.mast_angles_rad == r.mast_angles_rad
        assert d.robot.cable.tension_max_n == c.tension_max_n
        assert d.robot.winch.rate_max_m_s == w.rate_max_m_s


def test_vibration_is_the_documented_sine(robot):
    d = _draw(Randomization(), robot, 11)
    t = np.linspace(0.0, 2.0, 57)
    got = np.array([d.vibration_m(tk) for tk in t])
    amp, f, ph = d.vibration_amplitude_m, d.vibration_freq_hz, d.vibration_phase_rad
    np.testing.assert_allclose(got, amp * np.sin(2 * np.pi * f * t[:, None] + ph), atol=1e-18)
    assert np.all(np.abs(got) <= amp)


@pytest.mark.parametrize("off", [False, Randomization.none()])
def test_off_is_the_nominal_robot_with_ideal_sensors(robot, off):
    rand = Randomization.from_config(off)
    assert rand == Randomization.none()
    for seed in (0, 1):
        d = _draw(rand, robot, seed)
        assert d.robot == robot
        assert d.sensors == SensorParams.ideal()
        for arr in (d.mast_angle_offset_rad, d.mast_height_offset_m, d.vibration_amplitude_m):
            np.testing.assert_array_equal(arr, np.zeros(3))
        assert np.all(d.vibration_m(0.37) == 0.0)


def test_from_config_defaults_and_dict_overrides(robot):
    assert Randomization.from_config(True) == Randomization.from_config(None) == Randomization()
    rand = Randomization()
    assert Randomization.from_config(rand) is rand
    over = Randomization.from_config({"payload_scale": [1.1, 1.1], "winch_lag_scale": (2, 2)})
    assert over == dataclasses.replace(
        Randomization(), payload_scale=(1.1, 1.1), winch_lag_scale=(2.0, 2.0)
    )
    d = _draw(over, robot, 3)
    assert d.robot.end_effector_mass_kg == pytest.approx(1.1 * robot.end_effector_mass_kg)
    assert d.robot.winch.lag_s == pytest.approx(2.0 * robot.winch.lag_s)
    assert d.summary()["end_effector_mass_kg"] == d.robot.end_effector_mass_kg


@pytest.mark.parametrize(
    ("value", "match"),
    [
        ({"mass": (1, 2)}, r"unknown randomization key\(s\) \['mass'\]"),
        ({"payload_scale": (1.2, 0.8)}, "low <= high"),
        ({"payload_scale": (0.8,)}, "payload_scale must be"),
        ({"payload_scale": (0.8, float("nan"))}, "finite"),
        ({"payload_scale": (True, 1.0)}, "payload_scale must be"),
        ({"stiffness_scale": (0.0, 1.0)}, "stiffness_scale must be > 0"),
        ({"sensor_noise_scale": (-0.1, 1.0)}, "sensor_noise_scale must be >= 0"),
        ({"vibration_freq_hz": (-1.0, 1.0)}, "vibration_freq_hz must be >= 0"),
        ("yes", "randomization must be True, False, a dict or Randomization"),
    ],
)
def test_bad_settings_are_rejected(value, match):
    with pytest.raises(ValueError, match=match):
        Randomization.from_config(value)
