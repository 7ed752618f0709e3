"""UCPR-v0 against its specification (the shared contract: test_env_contract.py)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import ucpr_gym
from ucpr_gym.baselines import FeedbackController, ZeroCorrection
from ucpr_gym.envs.tracking.env import UcprTrackingEnv
from ucpr_gym.evaluation.loop import evaluate


def test_registered_ids_and_dt():
    assert "UCPR-v0" in ucpr_gym.ENV_IDS
    env = gym.make("UCPR-v0")
    assert env.spec.max_episode_steps == 500 == env.unwrapped.episode_steps
    assert env.unwrapped.dt == pytest.approx(0.02) and env.unwrapped.physics_dt == 1e-3
    env.close()


def test_spaces_and_info_contract():
    env = gym.make("UCPR-v0")
    obs, info = env.reset(seed=0)
    assert obs.dtype == np.float32 and obs.shape == env.observation_space.shape == (26,)
    assert env.action_space == gym.spaces.Box(-1, 1, (3,), np.float32)
    obs, r, term, trunc, info = env.step(np.zeros(3, np.float32))
    assert isinstance(r, float) and isinstance(term, bool) and isinstance(trunc, bool)
    for key in (
        "tracking_error_m",
        "path_error_m",
        "tensions_n",
        "tension_rate_n_s",
        "n_slack",
        "reward_terms",
        "measured_error_m",
        "winch_length_m",
    ):
        assert key in info
    assert set(info["reward_terms"]) == {
        "tracking",
        "tension_margin",
        "slack",
        "tension_smoothness",
        "action_smoothness",
        "failure",
    }
    w = env.unwrapped.weights
    assert r == pytest.approx(sum(w[k] * v for k, v in info["reward_terms"].items()))
    env.close()


def test_reset_options_replay_and_validation():
    env = UcprTrackingEnv(planner="random", path="random")
    _, info = env.reset(seed=3, options={"planner": "cycloid", "randomization": False})
    assert info["planner"] == "cycloid"
    assert info["domain"]["end_effector_mass_kg"] == 3.0
    with pytest.raises(ValueError, match=r"unknown reset option\(s\) \['speed'\]"):
        env.reset(options={"speed": 2})
    with pytest.raises(ValueError, match="options\\['planner'\\] must be one of"):
        env.reset(options={"planner": "linear"})
    env.close()


def test_bad_actions_and_lifecycle():
    env = gym.make("UCPR-v0").unwrapped
    with pytest.raises(RuntimeError, match="call reset"):
        env.step(np.zeros(3, np.float32))
    env.reset(seed=0)
    for bad, match in (
        (np.zeros(2), r"shape \(3,\), got \(2,\)"),
        (np.zeros((1, 3)), "shape"),
        (np.float32(0.0), "shape"),
        (np.array([0, np.nan, 0]), "finite"),
        (np.array([np.inf, 0, 0]), "finite"),
    ):
        with pytest.raises(ValueError, match=match):
            env.step(bad)
    # Out-of-range actions are clipped: +5 acts as +1.
    clone = gym.make("UCPR-v0").unwrapped
    clone.reset(seed=0)
    env.reset(seed=0)
    np.testing.assert_array_equal(env.step(np.full(3, 5.0))[0], clone.step(np.ones(3))[0])
    env.close()
    env.close()
    clone.close()
    with pytest.raises(RuntimeError, match="closed"):
        env.step(np.zeros(3))
    with pytest.raises(RuntimeError, match="closed"):
        env.reset()


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"planner": "linear"}, "planner must be one of"),
        ({"action_mode": "joint"}, "action_mode must be"),
        ({"speed": 0}, "speed must be a finite number > 0"),
        ({"control_hz": 30}, "not a multiple"),
        ({"render_mode": "ansi"}, "render_mode must be None or one of"),
        ({"reward_weights": {"trackng": 1.0}}, r"unknown reward weight\(s\) \['trackng'\]"),
        ({"randomization": {"mass": (1, 2)}}, r"unknown randomization key\(s\) \['mass'\]"),
        ({"randomization": {"payload_scale": (1.2, 0.8)}}, "low <= high"),
        ({"path": "/nonexistent.yaml"}, "no such file"),
        ({"n_loops": 0}, "n_loops must be an int >= 1"),
    ],
)
def test_bad_constructor_arguments(kwargs, match):
    with pytest.raises(ValueError, match=match):
        UcprTrackingEnv(**kwargs)


def test_env_truncates_itself_for_other_speeds():
    env = gym.make("UCPR-v0", speed=16.0, max_episode_steps=-1)  # no TimeLimit wrapper
    assert env.unwrapped.episode_steps == 250
    env.reset(seed=0)
    steps, trunc = 0, False
    while not trunc:
        _, _, term, trunc, _ = env.step(np.zeros(3, np.float32))
        steps += 1
        assert not term
    assert steps == 250
    env.close()


def test_episode_truncates_at_loop_end_with_success_flag():
    env = gym.make("UCPR-v0")
    env.reset(seed=0)
    steps, done = 0, False
    while not done:
        _, _, term, trunc, info = env.step(np.zeros(3, np.float32))
        steps += 1
        done = term or trunc
    assert trunc and not term and steps == 500
    assert isinstance(info["is_success"], bool) and "rms_tracking_error_m" in info
    env.close()


def test_render_rgb_array_shape():
    env = gym.make("UCPR-v0", render_mode="rgb_array", width=80, height=60)
    env.reset(seed=0)
    frame = env.render()
    assert frame.shape == (60, 80, 3) and frame.dtype == np.uint8 and frame.std() > 0
    env.close()


def test_nominal_robot_tracks_and_randomised_does_not():
    # Without randomisation the nominal feedforward is nearly exact; with it there is a real
    # tracking error for a correction to remove (the point of the benchmark).
    mk_nominal = lambda: gym.make("UCPR-v0", randomization=False)  # noqa: E731
    nominal = evaluate(mk_nominal, ZeroCorrection(), [0])
    randomised = evaluate(lambda: gym.make("UCPR-v0"), ZeroCorrection(), [0, 1, 2])
    assert nominal.mean("rms_error_m") < 2e-4
    assert randomised.mean("rms_error_m") > 5 * nominal.mean("rms_error_m")
    assert randomised.mean("slack_events") == 0


def test_feedback_baseline_beats_zero_correction():
    mk = lambda: gym.make("UCPR-v0")  # noqa: E731
    seeds = [20, 21, 22]
    zero = evaluate(mk, ZeroCorrection(), seeds)
    env = mk()
    pid = evaluate(mk, FeedbackController.for_env(env), seeds)
    env.close()
    assert pid.mean("rms_error_m") < 0.5 * zero.mean("rms_error_m")
    assert pid.mean("slack_events") == 0


def test_human_mode_without_display_is_a_clear_error(monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    with pytest.raises(RuntimeError, match="needs a display"):
        UcprTrackingEnv(render_mode="human")


GOLDEN_OBS = [
    -4.517600685e-02,
    -1.954968870e-01,
    -9.603370726e-02,
    -1.297380030e-01,
    -2.407210469e-01,
    -1.974631250e-01,
    7.741494570e-03,
    1.954968832e-02,
    8.398941718e-03,
    7.741494570e-03,
    1.954968832e-02,
    -1.062366292e-01,
    7.276664972e-01,
    4.984639883e-01,
    5.144762993e-01,
    -3.224191442e-02,
    -6.372062117e-02,
    -4.079405335e-04,
    -1.869383305e-01,
    -3.467625380e-01,
    -4.562912285e-01,
    5.376727786e-03,
    1.046412252e-02,
    1.499266364e-02,
    6.845471263e-01,
    7.289686203e-01,
]


def test_golden_regression():
    """Seed 2024 + fixed actions -> a stored observation and return (update on purpose only)."""
    env = gym.make("UCPR-v0")
    obs, _ = env.reset(seed=2024)
    actions = 0.5 * np.sin(np.arange(60)[:, None] * np.array([0.1, 0.2, 0.3]))
    total = 0.0
    for a in actions.astype(np.float32):
        obs, r, _, _, _ = env.step(a)
        total += r
    np.testing.assert_allclose(obs, GOLDEN_OBS, rtol=1e-5, atol=1e-6)
    assert total == pytest.approx(-6.857386981470998, rel=1e-6)
    env.close()


def test_spec_json_round_trip_and_time_limit_exact():
    env = gym.make("UCPR-v0", planner="cycloid", max_episode_steps=7)
    spec = gym.envs.registration.EnvSpec.from_json(env.spec.to_json())
    assert spec == env.spec and spec.kwargs["planner"] == "cycloid"
    env.reset(seed=0)
    for k in range(7):
        _, _, term, trunc, _ = env.step(np.zeros(3, np.float32))
        assert not term and trunc == (k == 6)
    env.close()


def test_failure_term_only_on_the_terminating_step():
    env = UcprTrackingEnv(max_error_m=0.0005)  # the feedforward alone errs ~1.4 mm
    env.reset(seed=3)
    failures, term = [], False
    while not term:
        _, r, term, trunc, info = env.step(np.zeros(3, np.float32))
        assert not trunc
        failures.append(info["reward_terms"]["failure"])
    assert failures[-1] == -1.0 and not any(failures[:-1])
    w = env.weights
    assert r == pytest.approx(sum(w[k] * v for k, v in info["reward_terms"].items()))
    assert r < -w["failure"] + 1.0
    env.close()
