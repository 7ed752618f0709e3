"""The UCPR-v0 cascade baseline: its nominal winch model and what its inner loop removes."""

from __future__ import annotations

import dataclasses

import gymnasium as gym
import numpy as np
import pytest

import ucpr_gym  # noqa: F401
from ucpr_gym.baselines import (
    CascadeController,
    FeedbackController,
    scripted_baselines,
)
from ucpr_gym.envs.randomization import Randomization
from ucpr_gym.evaluation.loop import evaluate


def test_winch_targets_are_the_feedforward_rest_lengths():
    env = gym.make("UCPR-v0")
    ctrl = CascadeController.for_env(env)
    obs, info = env.reset(seed=1)
    for _ in range(40):
        obs, _, _, _, info = env.step(np.full(3, 0.5, np.float32))
    base = env.unwrapped
    k = base._k
    rest, directions = ctrl.winch_targets(info["p_ref_m"], info["reference_tension_n"])
    np.testing.assert_allclose(rest, base._ff.rest_length_m[k], rtol=0, atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(directions, axis=1), 1.0, atol=1e-12)
    # A commanded shift δp changes the rest lengths by −U·δp to first order.
    dp = np.array([1e-4, -2e-4, 5e-5])
    shifted, _ = ctrl.winch_targets(info["p_ref_m"] + dp, info["reference_tension_n"])
    ea = base.nominal.cable.stiffness_ea_n
    first_order = -(directions @ dp) / (1.0 + info["reference_tension_n"] / ea)
    np.testing.assert_allclose(
        shifted - rest, first_order, rtol=0, atol=float(dp @ dp) / rest.min()
    )  # second-order remainder
    env.close()


def test_inner_loop_removes_the_winch_lag_error():
    """Only the winch lag differs from the model (×2): the pid leaves a velocity-following
    error that the encoder loop removes."""
    rand = dataclasses.replace(Randomization.none(), winch_lag_scale=(2.0, 2.0))
    mk = lambda: gym.make("UCPR-v0", randomization=rand)  # noqa: E731
    env = mk()
    pid = evaluate(mk, FeedbackController.for_env(env), [20, 21])
    cascade = evaluate(mk, CascadeController.for_env(env), [20, 21])
    env.close()
    assert cascade.mean("rms_error_m") < 0.3 * pid.mean("rms_error_m")
    assert cascade.mean("slack_events") == 0
    assert cascade.mean("tension_ripple_n_s") < 1.1 * pid.mean("tension_ripple_n_s")


def test_cascade_is_a_baseline_and_works_on_any_instance():
    env_a, env_b = gym.make("UCPR-v0"), gym.make("UCPR-v0")
    names = [b.name for b in scripted_baselines(env_a)]
    assert names[:5] == ["oracle", "zero", "integral", "cascade", "calibrating_cascade"]
    ctrl = CascadeController.for_env(env_a)
    for env in (env_b, env_a):  # bound to the nominal model, not to one instance
        obs, info = env.reset(seed=3)
        ctrl.reset()
        a = ctrl.act(obs, info)
        assert a.shape == (3,) and a.dtype == np.float32 and np.all(np.abs(a) <= 1)
    with pytest.raises(ValueError, match="kw must be >= 0"):
        CascadeController.for_env(env_a, kw=-1.0)
    cable = gym.make("UCPR-v0", action_mode="cable")
    with pytest.raises(ValueError, match="action_mode='cartesian'"):
        CascadeController.for_env(cable)
    for env in (env_a, env_b, cable):
        env.close()


def test_the_tuned_feedback_controller_is_an_integrator_named_integral_with_pid_as_alias():
    from ucpr_gym.baselines import canonical_baseline_name
    from ucpr_gym.baselines.tracking import FeedbackController

    ctrl = FeedbackController(dt_s=0.02, max_correction_m=0.01, max_rate_m_s=0.01)
    assert ctrl.name == "integral" and ctrl.kp == 0.0 and ctrl.kd == 0.0 and ctrl.ki > 0
    with pytest.warns(DeprecationWarning, match="'integral'"):
        assert canonical_baseline_name("pid") == "integral"
    assert canonical_baseline_name("cascade") == "cascade"


def _first_warm_start(planner: str, rand: Randomization) -> tuple[np.ndarray, np.ndarray]:
    """The first measured error e₀ and the warm start k_i·I₀ the cascade takes from it."""
    env = gym.make("UCPR-v0", planner=planner, randomization=rand)
    obs, info = env.reset(seed=0)
    ctrl = CascadeController.for_env(env)
    ctrl.act(obs, info)
    e0 = np.asarray(info["measured_error_m"])
    with pytest.warns(DeprecationWarning, match="warm_start=False"):
        cold = CascadeController.for_env(env, warm_start=False)
    cold.act(obs, info)
    np.testing.assert_allclose(cold._integral[0], e0 * ctrl.dt_s, rtol=0, atol=1e-15)
    env.close()
    return e0, (ctrl._integral[0] - e0 * ctrl.dt_s) * ctrl.ki


@pytest.mark.parametrize("planner", ["quintic", "unplanned"])
def test_warm_start_takes_the_persistent_part_of_the_first_error(planner):
    """The (near-)nominal robot with ideal sensors starts off the reference by the lag term
    of its start command (mm for the unplanned reference's velocity jump, µm for the quintic's
    jerk), which the encoders see and the motion removes: the warm start leaves ≥ 95 % of it
    out (a persistent offset, unseen by the encoders, is taken whole: the pid's rule)."""
    # 5 % more payload (a sag of µm, kept in the warm start): the nominal robot's start is
    # an equilibrium fsolve finds only to 7e-6 N, at the edge of the env's tolerance
    payload = dataclasses.replace(Randomization.none(), payload_scale=(1.05, 1.05))
    e0, warm = _first_warm_start(planner, payload)
    if planner == "unplanned":  # mm off, nearly all of it the lag term
        assert np.abs(e0).max() > 1e-4
        assert np.abs(warm).max() < 0.05 * np.abs(e0).max()
    else:  # µm: the sag (z) is kept, the jerk's lag term (x) left out
        assert abs(e0[0]) > 1e-7 and abs(warm[0]) < 0.05 * abs(e0[0])
        assert abs(e0[2]) > 1e-6 and abs(warm[2] - e0[2]) < 0.01 * abs(e0[2])


def test_warm_start_takes_an_offset_the_encoders_do_not_see():
    """Encoders on their targets (a calibration or payload offset): the warm start is e₀."""
    env = gym.make("UCPR-v0")
    ctrl = CascadeController.for_env(env)
    env.close()
    p_ref, tension = np.array([0.01, -0.02, 0.3]), np.array([9.0, 10.0, 11.0])
    rest, _ = ctrl.winch_targets(p_ref, tension)
    e0 = np.array([1e-3, -5e-4, 2e-4])
    info = {
        "measured_error_m": e0,
        "correction_m": np.zeros(3),
        "p_ref_m": p_ref,
        "reference_tension_n": tension,
        "winch_length_m": rest,
    }
    ctrl.act(None, info)
    np.testing.assert_allclose(
        (ctrl._integral[0] - e0 * ctrl.dt_s) * ctrl.ki, e0, rtol=0, atol=1e-15
    )
