"""``identified_feedforward``: the winch model its estimators use against the simulator, the lag
and vibration estimators against known draws, and the controller on randomised episodes."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import ucpr_gym  # noqa: F401
from ucpr_gym.baselines.calibration import CalibratingCascade
from ucpr_gym.baselines.identification import (
    IdentifiedFeedforward,
    LagEstimator,
    VibrationEstimator,
    vibration_band_hz,
    winch_response_m,
)
from ucpr_gym.baselines.oracle import oracle_corrections
from ucpr_gym.evaluation.loop import evaluate
from ucpr_gym.params import load_robot

WINCH = load_robot().winch
DT, N_SUB = 0.02, 20


def _drive(env, policy, steps):
    """Run ``policy`` for ``steps`` control steps from a reset env; the infos (reset first)."""
    obs, info = env.reset(seed=env._test_seed)
    policy.reset()
    infos = [info]
    for _ in range(steps):
        obs, _, terminated, truncated, info = env.step(policy.act(obs, info))
        infos.append(info)
        assert not (terminated or truncated)
    return infos


def test_winch_response_is_the_simulator_step_for_step():
    """With the episode's true lag and vibration, the model predicts every encoder reading of
    the simulator from the one before (the command ramped over the substeps, the drum rate at
    the law's demand): the estimators' model is the simulator's, not an approximation."""
    env = gym.make("UCPR-v0")
    env._test_seed = 11
    u = env.unwrapped
    policy = CalibratingCascade.for_env(env)
    infos = _drive(env, policy, 60)
    d = u.domain
    worst = 0.0
    for k in range(1, len(infos)):
        before, now = infos[k - 1], infos[k]
        c0 = u.winch_command(k - 1, before["correction_m"])
        if k > 1:  # the reset settles on the start command without the vibration
            c0 = c0 + d.vibration_m((k - 1) * u.dt)
        c1 = u.winch_command(k, now["correction_m"]) + d.vibration_m(k * u.dt)
        predicted = winch_response_m(
            before["winch_length_m"], c0, c1, d.robot.winch.lag_s, WINCH, u.dt, u.n_substeps
        )
        worst = max(worst, float(np.max(np.abs(predicted - now["winch_length_m"]))))
    assert worst < 1e-9  # measured 1.1e-16: float rounding
    env.close()


def _lag_data(true_lag_s, vibration=None, steps=200):
    """Rest lengths through the winch law at ``true_lag_s`` under smooth commands (plus a
    vibration v_k on the commands); yields (rest before, command before, command, rest after)."""
    rest, command = np.full(3, 1.5), np.full(3, 1.5)
    v_prev = np.zeros(3) if vibration is None else vibration(0)
    for k in range(1, steps):
        new = 1.5 + 2e-3 * np.sin(2 * np.pi * 0.7 * k * DT + np.arange(3))
        v = np.zeros(3) if vibration is None else vibration(k)
        after = winch_response_m(rest, command + v_prev, new + v, true_lag_s, WINCH, DT, N_SUB)
        yield k, rest, command, new, after
        rest, command, v_prev = after, new, v


def test_lag_estimator_chooses_the_grid_lag_nearest_the_truth():
    true_lag = 1.37 * WINCH.lag_s
    est = LagEstimator(WINCH, DT, N_SUB)
    for _, rest, c0, c1, after in _lag_data(true_lag):
        before = est.lag_s
        est.update(rest, c0, c1, after)
        # the prediction kept for the vibration fit is the law's at the estimate before it
        assert est.prior_lag_s == before
        np.testing.assert_array_equal(
            est.prior_prediction_m, winch_response_m(rest, c0, c1, before, WINCH, DT, N_SUB)
        )
    assert est.lag_s == est.lags_s[np.argmin(np.abs(est.lags_s - true_lag))]
    with pytest.raises(ValueError, match="nominal lag"):
        LagEstimator(WINCH.__class__(WINCH.rate_max_m_s, WINCH.accel_max_m_s2, 0.0), DT, N_SUB)


def test_vibration_estimator_recovers_each_winch_sinusoid():
    """Residuals of a known vibration through the law: amplitude, frequency and phase come back;
    a winch that does not vibrate explains nothing."""
    lag = WINCH.lag_s
    amp, freq, phase = (
        np.array([6e-5, 2e-5, 0.0]),
        np.array([4.3, 10.77, 7.0]),
        np.array([1.0, -2.5, 0.3]),
    )

    def vib(k):
        return amp * np.sin(2 * np.pi * freq * k * DT + phase)

    est = VibrationEstimator(WINCH, DT, N_SUB, (3.0, 12.0))
    for k, rest, c0, c1, after in _lag_data(lag, vib, steps=300):
        predicted = winch_response_m(rest, c0, c1, lag, WINCH, DT, N_SUB)
        est.update(k, after - predicted, lag)
    a, f, p, share = est.estimate()
    np.testing.assert_allclose(a[:2], amp[:2], rtol=1e-3)
    np.testing.assert_allclose(f[:2], freq[:2], atol=5e-4)
    np.testing.assert_allclose(np.angle(np.exp(1j * (p[:2] - phase[:2]))), 0.0, atol=0.02)
    assert share[0] > 0.999 and share[1] > 0.999 and share[2] == 0.0
    with pytest.raises(ValueError, match="Nyquist"):
        VibrationEstimator(WINCH, DT, N_SUB, (3.0, 30.0))


def test_oracle_corrections_of_some_steps_are_the_episode_rows():
    env = gym.make("UCPR-v0")
    env.reset(seed=3)
    u = env.unwrapped
    steps = np.array([0, 7, 250, u.episode_steps])
    np.testing.assert_array_equal(oracle_corrections(u, steps=steps), oracle_corrections(u)[steps])
    env.close()


def test_identified_feedforward_identifies_the_draw_and_needs_a_reset():
    """On a randomised episode, after two seconds: the winch lag within 1 %, the frequency of
    every clearly vibrating winch within 0.05 Hz, the mast heights within 0.1 mm (measured
    0.24 %, 0.021 Hz, 0.053 mm)."""
    env = gym.make("UCPR-v0")
    env._test_seed = 7
    policy = IdentifiedFeedforward.for_env(env)
    with pytest.raises(RuntimeError, match="reset"):
        policy.act(None, {})
    _drive(env, policy, 100)
    d = env.unwrapped.domain
    assert abs(policy.lag.lag_s / d.robot.winch.lag_s - 1) < 0.01
    plan = policy.domain()
    vibrating = d.vibration_amplitude_m > 2e-5
    assert vibrating.any()
    np.testing.assert_allclose(
        plan.vibration_freq_hz[vibrating], d.vibration_freq_hz[vibrating], atol=0.05
    )
    np.testing.assert_allclose(plan.mast_height_offset_m, d.mast_height_offset_m, atol=1e-4)
    env.close()


@pytest.mark.slow
def test_identified_feedforward_beats_the_calibrating_cascade_on_training_seeds():
    """Lower RMS error and less ripple than ``calibrating_cascade`` (measured on seeds 40–45:
    0.101 vs 0.172 mm, 9.5 vs 19.6 N/s; the validation-seed figures are in
    docs/results/baselines.md)."""
    env = gym.make("UCPR-v0")
    seeds = range(40, 46)
    calib = evaluate(lambda: env, CalibratingCascade.for_env(env), seeds)
    env = gym.make("UCPR-v0")
    ident = evaluate(lambda: env, IdentifiedFeedforward.for_env(env), seeds)
    assert ident.mean("rms_error_m") < 0.9 * calib.mean("rms_error_m")
    assert ident.mean("tension_ripple_n_s") < calib.mean("tension_ripple_n_s")
    assert ident.mean("slack_events") == 0


def test_the_vibration_band_stays_below_the_control_rate_s_nyquist_frequency():
    """At 50 Hz the default 3-12 Hz is fitted as drawn; at 10 Hz (Nyquist 5 Hz) the sampled
    vibration is aliased into 0-5 Hz, so the whole band below 5 Hz is; the controller runs at
    20 Hz (Nyquist 10 Hz) and with the randomisation off."""
    assert vibration_band_hz((3.0, 12.0), 0.02) == (3.0, 12.0)
    lo, hi = vibration_band_hz((3.0, 12.0), 0.1)
    assert 0 < lo < 0.1 and 4.9 < hi < 5.0
    assert vibration_band_hz((0.0, 0.0), 0.02)[0] > 0
    for kwargs in ({"control_hz": 20}, {"randomization": False}):
        env = gym.make("UCPR-v0", **kwargs)
        env._test_seed = 2
        policy = IdentifiedFeedforward.for_env(env)
        _drive(env, policy, 20)
        # no vibration drawn: none fitted, none planned
        fitted = policy.vibration_fit.n_steps
        assert fitted == (18 if kwargs.get("control_hz") else 0)  # steps 2-19 of 20 acts
        env.close()
    env = gym.make("UCPR-v0")
    env._test_seed = 2
    ablation = IdentifiedFeedforward(env, vibration=False)
    _drive(env, ablation, 20)
    assert ablation.vibration_fit.n_steps == 0 and not ablation.domain().vibration_amplitude_m.any()
    env.close()
