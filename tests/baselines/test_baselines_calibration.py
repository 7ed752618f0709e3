"""The online mast calibration of UCPR-v0: the estimator against the model, and the
calibrating cascade against the cascade on the simulator."""

from __future__ import annotations

import dataclasses

import gymnasium as gym
import numpy as np
import pytest

import ucpr_gym  # noqa: F401
from ucpr_gym.baselines import CascadeController, scripted_baselines
from ucpr_gym.baselines.calibration import (
    CalibratingCascade,
    MastOffsetEstimator,
    offset_prior,
)
from ucpr_gym.envs.randomization import Randomization
from ucpr_gym.evaluation.loop import evaluate
from ucpr_gym.laws.cable import prestretched_rest_length_m
from ucpr_gym.model.kinematics import cable_lengths, make_q

ANGLES = np.array([2.1e-3, -1.4e-3, 0.6e-3])
HEIGHTS = np.array([-1.5e-3, 0.8e-3, 1.9e-3])
STRETCH = 0.15  # the true stretch is (1 + c) T/EA


def _nominal():
    """UCPR-v0's nominal robot (the env that holds it closed at once: an open PyBullet
    connection would count in the leak tests)."""
    env = gym.make("UCPR-v0")
    robot = env.unwrapped.nominal
    env.close()
    return robot


def _synthetic():
    """A loop of the UCPR-v0 reference run exactly with the masts at ANGLES/HEIGHTS: the
    encoders' rest lengths of that geometry, and the (zero, noise-free) measured error."""
    env = gym.make("UCPR-v0")
    base = env.unwrapped
    env.reset(seed=0)
    plan = base.feedforward_plan()
    robot = base.nominal
    p, tension = plan.p_m, plan.tension_n
    true_length = cable_lengths(robot, make_q(p, ANGLES, HEIGHTS))
    rest = prestretched_rest_length_m(
        true_length, (1 + STRETCH) * tension, robot.cable.stiffness_ea_n
    )
    env.close()
    error = np.zeros_like(p)
    return robot, rest, tension, p, error


def _estimate(robot, rest, tension, p, error, delay, n=None):
    """The estimate from noise-free data: the noise level set far below the motion
    capture's, so that the data, not the prior, decide."""
    mean, std = offset_prior(Randomization())
    est = MastOffsetEstimator(robot, delay, mean, std, noise_m=1e-7)
    for k in range(len(p) if n is None else n):
        est.update(rest[k][None], tension[k][None], p[k][None], error[k][None])
    return est


def test_estimator_recovers_the_offsets_of_the_model():
    robot, rest, tension, p, error = _synthetic()
    est = _estimate(robot, rest, tension, p, error, delay=0)
    off = est.offsets[0]
    # the residual is linear in the offsets up to terms O(Δ²): µm at these mm offsets
    np.testing.assert_allclose(off[:3], ANGLES, rtol=0, atol=2e-5)
    np.testing.assert_allclose(off[3:], HEIGHTS, rtol=0, atol=1e-5)
    # the stretch share is identified only roughly: the stretch it scales is ~0.1 mm
    np.testing.assert_allclose(est.stretch_share[0], STRETCH, rtol=0, atol=0.08)
    # with the motion capture's noise level the prior shrinks the estimate, within its spread
    mean, std = offset_prior(Randomization())
    shrunk = MastOffsetEstimator(robot, 0, mean, std)
    for k in range(len(p)):
        shrunk.update(rest[k][None], tension[k][None], p[k][None], error[k][None])
    assert np.all(np.abs(shrunk.offsets[0] - np.r_[ANGLES, HEIGHTS]) < 0.2 * std)


def test_without_data_the_estimate_is_the_prior_and_a_switched_off_range_pins_it():
    mean, std = offset_prior(Randomization())
    np.testing.assert_allclose(mean, 0.0)
    np.testing.assert_allclose(std, np.repeat([3e-3, 2e-3], 3) / np.sqrt(3))
    robot = _nominal()
    assert not MastOffsetEstimator(robot, 1, mean, std).offsets.any()
    shifted = dataclasses.replace(
        Randomization.none(), mast_height_offset_m=(0.001, 0.001), mast_angle_offset_rad=(0, 0)
    )
    mean0, std0 = offset_prior(shifted)
    robot_, rest, tension, p, error = _synthetic()
    est = MastOffsetEstimator(robot_, 0, mean0, std0)
    for k in range(50):
        est.update(rest[k][None], tension[k][None], p[k][None], error[k][None])
    # the data say HEIGHTS, the prior (width ~1e-7) says 1 mm and 0 rad: the prior wins
    np.testing.assert_allclose(est.offsets[0], np.r_[np.zeros(3), np.full(3, 1e-3)], atol=1e-6)


def test_the_delay_buffer_aligns_the_measurement_with_the_encoders():
    """The motion capture is ``delay`` steps old; the estimator pairs it with the encoders'
    and the plan's values of that step. The same data read as if undelayed fit worse."""
    delay = 2
    env = gym.make("UCPR-v0")
    base = env.unwrapped
    env.reset(seed=0)
    plan = base.feedforward_plan()
    robot = base.nominal
    env.close()
    p_true = plan.p_m + 1e-3 * np.sin(np.arange(len(plan.p_m)) * 0.05)[:, None]  # off the plan
    true_length = cable_lengths(robot, make_q(p_true, ANGLES, HEIGHTS))
    rest = prestretched_rest_length_m(true_length, plan.tension_n, robot.cable.stiffness_ea_n)
    k = np.arange(len(p_true))
    old = np.maximum(k - delay, 0)
    error = p_true[old] - plan.p_m[old]  # what the env's measured_error_m is
    mean, std = offset_prior(Randomization())
    fits = {}
    for assumed in (delay, 0):
        est = MastOffsetEstimator(robot, assumed, mean, std, noise_m=1e-7)
        for j in k:
            est.update(rest[j][None], plan.tension_n[j][None], plan.p_m[j][None], error[j][None])
        fits[assumed] = np.abs(est.offsets[0] - np.r_[ANGLES, HEIGHTS])
    assert fits[delay][:3].max() < 3e-5 and fits[delay][3:].max() < 1e-5
    assert fits[0].max() > 10 * fits[delay].max()


def test_reset_mask_restarts_only_those_rows():
    robot, rest, tension, p, error = _synthetic()
    mean, std = offset_prior(Randomization())
    est = MastOffsetEstimator(robot, 1, mean, std, num_envs=2)
    for k in range(30):
        est.update(*(np.repeat(a[k][None], 2, 0) for a in (rest, tension, p, error)))
    kept = est.offsets[1].copy()
    assert np.abs(kept).max() > 1e-4
    est.reset(np.array([True, False]))
    assert not est.offsets[0].any()
    np.testing.assert_array_equal(est.offsets[1], kept)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(prior_mean=np.zeros(5)), "prior_mean and prior_std must have shape"),
        (dict(prior_std=np.zeros(6)), "with std > 0"),
        (dict(delay_steps=-1), "delay_steps must be >= 0"),
        (dict(delay_steps=1.5), "delay_steps must be an int"),
        (dict(noise_m=0.0), "noise_m, stretch_std > 0"),
    ],
)
def test_estimator_refuses_bad_settings(kwargs, match):
    robot = _nominal()
    args = dict(robot=robot, delay_steps=1, prior_mean=np.zeros(6), prior_std=np.ones(6))
    with pytest.raises(ValueError, match=match):
        MastOffsetEstimator(**(args | kwargs))


def test_winch_targets_at_the_true_offsets_are_the_true_feedforward_rest_lengths():
    env = gym.make("UCPR-v0")
    base = env.unwrapped
    env.reset(seed=3)
    ctrl = CascadeController.for_env(env)
    true = base.feedforward_plan(None, ANGLES, HEIGHTS)
    rest, _ = ctrl.winch_targets(true.p_m, true.tension_n, np.r_[ANGLES, HEIGHTS])
    np.testing.assert_allclose(rest, true.rest_length_m, rtol=0, atol=1e-12)
    nominal, _ = ctrl.winch_targets(true.p_m, true.tension_n)
    assert np.abs(nominal - rest).max() > 1e-3  # the offsets move the pulleys by mm
    env.close()


def test_calibrating_cascade_removes_the_mast_calibration_error():
    """Only the mast offsets differ from the model (ideal sensors): the cascade's slow outer
    loop leaves an error along the path that the calibrated inner loop removes, and the
    estimate ends near the episode's offsets."""
    rand = dataclasses.replace(
        Randomization.none(),
        mast_angle_offset_rad=(-0.003, 0.003),
        mast_height_offset_m=(-0.002, 0.002),
    )
    mk = lambda: gym.make("UCPR-v0", randomization=rand)  # noqa: E731
    env = mk()
    cascade = evaluate(mk, CascadeController.for_env(env), [30, 31])
    calib = CalibratingCascade.for_env(env)
    assert calib.name == "calibrating_cascade"
    obs, info = env.reset(seed=30)
    calib.reset()
    done = False
    while not done:
        obs, _, term, trunc, info = env.step(calib.act(obs, info))
        done = term or trunc
    d = env.unwrapped.domain
    est = calib.estimator.offsets[0]
    assert np.abs(est[:3] - d.mast_angle_offset_rad).max() < 3e-4
    assert np.abs(est[3:] - d.mast_height_offset_m).max() < 3e-5
    result = evaluate(mk, CalibratingCascade.for_env(env), [30, 31])
    env.close()
    assert result.mean("rms_error_m") < 0.75 * cascade.mean("rms_error_m")  # measured 0.65
    assert result.mean("slack_events") == 0


def test_calibrating_cascade_beats_the_cascade_on_the_default_task():
    """UCPR-v0 defaults (every randomisation on), three seeds outside any tuning set."""
    env = gym.make("UCPR-v0")
    mk = lambda: gym.make("UCPR-v0")  # noqa: E731
    seeds = [40, 41, 42]
    cascade = evaluate(mk, CascadeController.for_env(env), seeds)
    calib = evaluate(mk, CalibratingCascade.for_env(env), seeds)
    env.close()
    assert calib.mean("rms_error_m") < 0.95 * cascade.mean("rms_error_m")  # measured 0.92
    assert calib.mean("tension_ripple_n_s") < 1.05 * cascade.mean("tension_ripple_n_s")
    assert calib.mean("slack_events") == 0


def test_calibrating_cascade_is_the_default_expert_and_identified_feedforward_last():
    from ucpr_gym.baselines import default_expert
    from ucpr_gym.training.evaluate.models import BASELINE_NAMES

    env = gym.make("UCPR-v0")
    names = [b.name for b in scripted_baselines(env)]
    assert names == list(BASELINE_NAMES["UCPR-v0"])  # what `ucpr evaluate --help` lists
    assert names[-2:] == ["calibrating_cascade", "identified_feedforward"]
    assert default_expert(env) == "calibrating_cascade"  # the last that also runs batched
    env.close()
    cable = gym.make("UCPR-v0", action_mode="cable")
    assert [b.name for b in scripted_baselines(cable)] == [
        "oracle",
        "zero",
        "identified_feedforward",
    ]
    assert default_expert(cable) == "zero"
    cable.close()


def test_calibrating_cascade_refuses_an_estimator_of_other_rows_and_defaults_to_v0():
    robot = _nominal()
    mean, std = offset_prior(Randomization())
    two = MastOffsetEstimator(robot, 1, mean, std, num_envs=2)
    with pytest.raises(ValueError, match="the estimator has 2 rows, the controller 1"):
        CalibratingCascade(robot, 0.02, 0.01, 0.01, estimator=two)
    ctrl = CalibratingCascade(robot, 0.02, 0.01, 0.01)
    assert ctrl.estimator.delay == 1 and ctrl.ki == 0.3 and not ctrl.warm_start
    env = gym.make("UCPR-v0", sensor_delay_steps=3)
    assert CalibratingCascade.for_env(env).estimator.delay == 3
    env.close()
