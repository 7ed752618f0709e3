"""The privileged ``oracle`` baseline of UCPR-v0: the feedforward with the true parameters."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import ucpr_gym  # noqa: F401
from ucpr_gym.baselines import OracleFeedforward, ZeroCorrection, scripted_baselines
from ucpr_gym.baselines.oracle import KNOWLEDGE, forget, oracle_corrections
from ucpr_gym.evaluation.loop import evaluate

FAST = {"speed": 16.0, "control_hz": 10}  # 50-step episodes (for the plans, not episodes)


def _bound(policy_of, **kwargs):
    """An env of the default task (500 steps) and ``policy_of(env)`` bound to it."""
    env = gym.make("UCPR-v0", max_episode_steps=-1, **kwargs)
    return env, policy_of(env)


@pytest.mark.parametrize("action_mode", ["cartesian", "cable"])
def test_corrections_make_the_command_the_true_feedforward(action_mode):
    """δ*: the env's winch command for δ*_k plus the episode's vibration is the feedforward
    planned for the drawn robot and mast offsets; that plan differs from the nominal one."""
    env = gym.make("UCPR-v0", action_mode=action_mode, **FAST)
    env.reset(seed=7)
    base = env.unwrapped
    delta = oracle_corrections(base)
    k = np.arange(base.episode_steps + 1)
    d = base.domain
    true = base.feedforward_plan(d.robot, d.mast_angle_offset_rad, d.mast_height_offset_m)
    vibration = np.stack([d.vibration_m(t) for t in k * base.dt])
    np.testing.assert_allclose(
        base.winch_command(k, delta) + vibration, true.command_m, rtol=0, atol=1e-12
    )
    assert np.abs(true.command_m - base.feedforward_plan().command_m).max() > 1e-4
    assert np.abs(delta).max() <= base.max_correction_m
    env.close()


def test_without_randomisation_the_oracle_is_the_zero_baseline():
    env, oracle = _bound(OracleFeedforward.for_env, randomization=False)
    env.reset(seed=3)
    assert np.abs(oracle_corrections(env.unwrapped)).max() < 1e-12
    a = evaluate(lambda: env, oracle, [3, 4])
    env, zero = _bound(lambda e: ZeroCorrection(), randomization=False)
    b = evaluate(lambda: env, zero, [3, 4])
    for ea, eb in zip(a.episodes, b.episodes, strict=True):
        assert ea.steps == eb.steps == 500
        assert abs(ea.rms_error_m - eb.rms_error_m) < 1e-9
        assert abs(ea.episode_return - eb.episode_return) < 1e-6


def test_with_randomisation_the_oracle_beats_zero_on_every_seed():
    seeds = [10, 11, 12, 13]
    env, oracle = _bound(OracleFeedforward.for_env)
    a = evaluate(lambda: env, oracle, seeds)
    env, zero = _bound(lambda e: ZeroCorrection())
    b = evaluate(lambda: env, zero, seeds)
    for ea, eb in zip(a.episodes, b.episodes, strict=True):
        assert ea.steps == eb.steps == 500 and ea.slack_events == 0
        assert ea.rms_error_m < 0.5 * eb.rms_error_m


def test_the_oracle_is_a_baseline_bound_to_its_env():
    env = gym.make("UCPR-v0", **FAST)
    oracle = scripted_baselines(env)[0]
    assert oracle.name == "oracle" and oracle.env is env.unwrapped
    with pytest.raises(RuntimeError, match="call reset"):
        oracle.act(None, {})
    obs, info = env.reset(seed=1)
    oracle.reset()
    a = oracle.act(obs, info)
    assert a.shape == (3,) and a.dtype == np.float32 and np.all(np.abs(a) <= 1)
    cable = gym.make("UCPR-v0", action_mode="cable", **FAST)
    assert [b.name for b in scripted_baselines(cable)] == [
        "oracle",
        "zero",
        "identified_feedforward",
    ]
    for e in (env, cable):
        e.close()


def test_a_reference_the_true_robot_cannot_run_is_planned_without_limits():
    """A payload the nominal check does not know needs more than T_max: the oracle still
    plans (its corrections are those of the limit-free plan)."""
    import dataclasses

    from ucpr_gym.envs.randomization import Randomization
    from ucpr_gym.model.dynamics import InfeasibleTensionError

    heavy = dataclasses.replace(Randomization.none(), payload_scale=(12.0, 12.0))
    env = gym.make("UCPR-v0", randomization=heavy, **FAST)
    env.reset(seed=0)
    base = env.unwrapped
    with pytest.raises(InfeasibleTensionError):
        base.feedforward_plan(base.domain.robot)
    delta = oracle_corrections(base)
    assert np.all(np.isfinite(delta)) and np.abs(delta).max() > 0
    env.close()


def test_forget_resets_exactly_the_named_groups_to_nominal():
    env = gym.make("UCPR-v0", **FAST)
    env.reset(seed=5)
    base = env.unwrapped
    d = base.domain
    assert np.abs(d.mast_height_offset_m).max() > 0 and np.abs(d.vibration_amplitude_m).max() > 0
    f = forget(d, base.nominal, ["mast_height", "vibration"])
    assert np.all(f.mast_height_offset_m == 0) and np.all(f.vibration_amplitude_m == 0)
    assert f.robot == d.robot and f.sensors == d.sensors
    np.testing.assert_array_equal(f.mast_angle_offset_rad, d.mast_angle_offset_rad)
    assert forget(d, base.nominal, ["robot"]).robot == base.nominal != d.robot
    n, r = base.nominal, d.robot
    assert n.end_effector_mass_kg != r.end_effector_mass_kg and n.cable != r.cable
    assert n.winch.lag_s != r.winch.lag_s
    payload = forget(d, n, ["payload"]).robot
    assert payload.end_effector_mass_kg == n.end_effector_mass_kg
    assert payload.cable == r.cable and payload.winch == r.winch
    cable = forget(d, n, ["cable"]).robot
    assert cable.cable == n.cable and cable.end_effector_mass_kg == r.end_effector_mass_kg
    lag = forget(d, n, ["winch_lag"]).robot
    assert lag.winch.lag_s == n.winch.lag_s and lag.cable == r.cable
    assert forget(d, n, ["payload", "cable", "winch_lag"]).robot == n
    assert forget(d, base.nominal, ()) == d
    # Knowing nothing, the oracle plans the nominal feedforward: no correction at all.
    blind = forget(d, base.nominal, KNOWLEDGE)
    assert np.abs(oracle_corrections(base, blind)).max() < 1e-12
    assert np.abs(oracle_corrections(base)).max() > 1e-4
    env.close()


@pytest.mark.parametrize("groups", [["robt"], ["robot", "sensors"], "mass"])
def test_forget_refuses_unknown_groups_by_name(groups):
    env = gym.make("UCPR-v0", **FAST)
    env.reset(seed=1)
    bad = groups if isinstance(groups, str) else [g for g in groups if g not in KNOWLEDGE][0]
    with pytest.raises(ValueError, match=f"unknown knowledge group.*{bad}"):
        OracleFeedforward(env, forget=groups)
    with pytest.raises(ValueError, match=bad):
        forget(env.unwrapped.domain, env.unwrapped.nominal, groups)
    env.close()


def test_an_oracle_that_forgets_the_mast_heights_plans_other_corrections():
    env = gym.make("UCPR-v0", **FAST)
    obs, info = env.reset(seed=2)
    full, partial = OracleFeedforward(env), OracleFeedforward(env, forget=["mast_height"])
    full.reset()
    partial.reset()
    assert partial.forget == ("mast_height",)
    assert np.abs(full._delta - partial._delta).max() > 1e-4
    env.close()
