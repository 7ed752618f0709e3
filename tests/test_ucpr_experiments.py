"""The UCPR-v0 experiment files: the residual config and the error-budget script's cases."""

from __future__ import annotations

import importlib.util
from dataclasses import fields
from pathlib import Path

import pytest

from ucpr_gym.envs.randomization import Randomization
from ucpr_gym.training.sb3.factory import load_hyperparams

REPO = Path(__file__).resolve().parents[1]


def _script(name: str):
    spec = importlib.util.spec_from_file_location(name, REPO / "scripts" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _refused(exc: pytest.ExceptionInfo, flag: str) -> None:
    """The script stopped with a one-line message naming ``flag`` (``SystemExit(message)``:
    exit status 1, the message on stderr), not with a success or bare status code."""
    code = exc.value.code
    assert isinstance(code, str) and code.startswith(f"{flag} must") and "\n" not in code, code


def test_native_residual_config_loads_for_ppo():
    raw, res = load_hyperparams(
        REPO / "configs/agents/ppo_ucpr_cascade_native.yaml", "ppo", "UCPR-v0"
    )
    assert res["residual_on"] == "cascade" and res["n_envs"] == 64
    assert res["n_steps"] * res["n_envs"] % res["batch_size"] == 0  # whole minibatches
    assert raw["learning_rate"] == 3.0e-4  # constant: a checkpoint is a shorter run


def test_error_budget_cases_randomise_one_factor_each():
    budget = _script("ucpr_error_budget")
    cases = budget._cases()
    none, default = Randomization.none(), Randomization()
    assert Randomization.from_config(cases["none"]) == none
    assert Randomization.from_config(cases["default"]) == default
    for name, value in cases.items():
        if not name.startswith("only "):
            continue
        factor = name.removeprefix("only ")
        drawn = Randomization.from_config(value)
        differs = {
            f.name for f in fields(Randomization) if getattr(drawn, f.name) != getattr(none, f.name)
        }
        expected = {factor, "vibration_freq_hz"} if factor == "vibration_amplitude_m" else {factor}
        assert differs == expected, name
    assert len([n for n in cases if n.startswith("only ")]) == len(fields(Randomization)) - 1


@pytest.mark.parametrize("text", ["10000-10019", "5-2"])
def test_error_budget_refuses_held_out_or_empty_seeds(text):
    with pytest.raises(SystemExit) as exc:
        _script("ucpr_error_budget")._seeds(text)
    _refused(exc, "--seeds")


@pytest.mark.parametrize("text", ["10000-10019", "9990-10009", "5-2"])
def test_oracle_knowledge_refuses_held_out_or_empty_seeds(text):
    with pytest.raises(SystemExit) as exc:
        _script("ucpr_oracle_knowledge")._seeds(text)
    _refused(exc, "--seeds")


def test_calibrated_cascade_is_the_cascade_without_mast_offsets_and_differs_with_them():
    """With no randomisation the calibration feedforward is zero and the controller is the
    cascade, action for action; with the default randomisation it shifts the cascade."""
    import gymnasium as gym
    import numpy as np

    from ucpr_gym.baselines.tracking import CascadeController

    knowledge = _script("ucpr_oracle_knowledge")

    def _cascade(env, gains):
        if not gains.get("warm_start", True):  # the deprecated cold-start cascade
            with pytest.warns(DeprecationWarning, match="warm_start=False"):
                return CascadeController.for_env(env, **gains)
        return CascadeController.for_env(env, **gains)

    fast = {"speed": 16.0, "control_hz": 10}
    low = {"ki": 0.3, "warm_start": False}
    cases = [
        (False, {}, {}, True),
        (True, {}, {}, False),
        (False, low, {"absolute": True, **low}, True),
        (True, low, {"absolute": True, **low}, False),
        (
            True,
            low,
            {"absolute": True, "unknown": ("robot", "vibration", "mast_angle"), **low},
            False,
        ),
    ]
    for randomization, gains, calibrated, equal in cases:
        actions = []
        for make in (
            lambda e, gains=gains: _cascade(e, gains),
            lambda e, calibrated=calibrated: knowledge.CalibratedCascade.for_env(e, **calibrated),
        ):
            env = gym.make("UCPR-v0", randomization=randomization, **fast)
            ctrl = make(env)
            obs, info = env.reset(seed=4)
            ctrl.reset()
            run, done = [], False
            while not done:
                a = ctrl.act(obs, info)
                run.append(a)
                obs, _, terminated, truncated, info = env.step(a)
                done = terminated or truncated
            actions.append(np.array(run))
            env.close()
        assert np.array_equal(actions[0], actions[1]) == equal, (randomization, calibrated)
    with pytest.raises(RuntimeError, match="reset"):
        knowledge.CalibratedCascade.for_env(gym.make("UCPR-v0", **fast)).act_batch(None, {})


def test_probe_offset_features_are_the_true_offsets_and_their_products_with_the_path():
    import gymnasium as gym
    import numpy as np

    probe = _script("ucpr_residual_probe")
    env = gym.make("UCPR-v0", speed=16.0, control_hz=10)
    obs, _ = env.reset(seed=3)
    rows = np.stack([obs, obs * 0.5])
    x = probe.offset_features(env, rows)
    d = env.unwrapped.domain
    theta = np.r_[d.mast_angle_offset_rad, d.mast_height_offset_m] * 1e3
    assert x.shape == (2, 6 + 6 * 8)
    np.testing.assert_allclose(x[:, :6], np.repeat(theta[None], 2, axis=0))
    names = list(env.unwrapped.observation_names)
    s = rows[:, names.index("phase_sin")]
    np.testing.assert_allclose(x[:, 6 + 8 * 5], theta[5] * s)  # height 3 × phase sin
    env.close()
    off = gym.make("UCPR-v0", randomization=False, speed=16.0, control_hz=10)
    obs, _ = off.reset(seed=3)
    assert not probe.offset_features(off, obs[None]).any()
    off.close()


@pytest.mark.parametrize("text", ["10000-10019", "9999-10000", "3-1"])
def test_calibration_probe_refuses_held_out_or_empty_seeds(text):
    with pytest.raises(SystemExit) as exc:
        _script("ucpr_calibration_probe")._seeds(text)
    _refused(exc, "--seeds")


def test_calibration_probe_features_are_running_means_of_the_history():
    """Step 0's running mean is the first row's products; a constant history keeps it; the
    first observation is repeated; the ridge recovers a linear θ exactly."""
    import numpy as np

    probe = _script("ucpr_calibration_probe")
    names = [*probe.SIGNALS, "phase_sin", "phase_cos", "other"]
    rng = np.random.default_rng(0)
    obs = rng.normal(size=(7, len(names)))
    x = probe.episode_features(obs, names)
    n_obs, n_products = len(names), len(probe.SIGNALS) * 5
    assert x.shape == (7, 2 * n_obs + n_products)
    np.testing.assert_array_equal(x[:, :n_obs], np.repeat(obs[:1], 7, axis=0))
    np.testing.assert_array_equal(x[:, n_obs : 2 * n_obs], obs)
    running = x[:, 2 * n_obs :]
    s, c = obs[:, -3], obs[:, -2]
    np.testing.assert_allclose(
        running[0, 0:5],
        obs[0, 0] * np.array([1, s[0], c[0], 2 * s[0] * c[0], c[0] ** 2 - s[0] ** 2]),
    )
    np.testing.assert_allclose(running[3, 0], obs[:4, 0].mean())
    const = probe.episode_features(np.repeat(obs[:1], 5, axis=0), names)[:, 2 * n_obs :]
    np.testing.assert_allclose(const, np.repeat(const[:1], 5, axis=0))
    m, b = rng.normal(size=(4, 6)), rng.normal(size=6)
    vs = [rng.normal(size=4) for _ in range(30)]
    xs = [np.repeat(v[None], 10, axis=0) for v in vs]
    model = probe.fit(xs, [v @ m + b for v in vs])
    probe_v = rng.normal(size=(3, 4))
    np.testing.assert_allclose(probe.predict(model, probe_v), probe_v @ m + b, atol=0.05)


def test_calibrated_cascade_adds_the_angles_from_the_given_step():
    import gymnasium as gym
    import numpy as np

    knowledge = _script("ucpr_oracle_knowledge")
    heights = ("robot", "vibration", "mast_angle")
    plans = {}
    for key, kw in {
        "full": {},
        "heights": {"unknown": heights},
        "late": {"angles_from_step": 7},
    }.items():
        env = gym.make("UCPR-v0", speed=16.0, control_hz=10)
        ctrl = knowledge.CalibratedCascade.for_env(env, absolute=True, **kw)
        env.reset(seed=6)
        ctrl.reset()
        plans[key] = ctrl._ff
        env.close()
    assert np.abs(plans["full"] - plans["heights"]).max() > 1e-5
    np.testing.assert_array_equal(plans["late"][:7], plans["heights"][:7])
    np.testing.assert_array_equal(plans["late"][7:], plans["full"][7:])


def test_calibration_probe_batched_recording_equals_pybullet():
    import gymnasium as gym
    import numpy as np

    probe = _script("ucpr_calibration_probe")
    obs_b, theta_b, dropped = probe.record_batched([21, 22], num_envs=2)
    assert dropped == 0 and len(obs_b) == 2
    env = gym.make("UCPR-v0")
    for i, seed in enumerate((21, 22)):
        obs, theta, estimates = probe.record(env, seed)
        np.testing.assert_allclose(obs_b[i], obs, rtol=0, atol=1e-9)
        np.testing.assert_array_equal(theta_b[i], theta)
        assert estimates.shape == (len(obs), 6)
        # the scripted estimate has the heights (drawn in ±2 mm) within 0.3 mm by the end
        assert np.abs(estimates[-1, 3:] - theta[3:]).max() < 0.3
    env.close()


@pytest.mark.parametrize("text", ["10000-10019", "9999-10000", "5-2", "-3", "a-b", ""])
def test_seed_ranges_below_held_out_are_refused_in_one_line(text):
    from ucpr_gym.seeds import HELD_OUT_SEED, seed_range_below_held_out

    with pytest.raises(SystemExit) as exc:
        seed_range_below_held_out(text, "--fit-seeds")
    message = str(exc.value)
    assert message.startswith("--fit-seeds must be") and "\n" not in message
    assert seed_range_below_held_out("7") == [7]
    assert seed_range_below_held_out(f"0-{HELD_OUT_SEED - 1}")[-1] == HELD_OUT_SEED - 1


def test_baseline_robustness_scores_episodes_as_the_pybullet_loop():
    """The batched runs (3 seeds, 2 robots per batch) give each episode the RMS error of the
    PyBullet evaluation loop; a row whose episode ended in a step is read from
    ``final_info`` (the vector env has already reset it)."""
    import gymnasium as gym
    import numpy as np

    from ucpr_gym.baselines import CalibratingCascade
    from ucpr_gym.evaluation.loop import evaluate

    robust = _script("ucpr_baseline_robustness")
    r = robust.run_batched("calibrating_cascade", [31, 32, 33], num_envs=2)
    assert r["early"] == [] and len(r["rms_m"]) == 3
    env = gym.make("UCPR-v0")
    pybullet = evaluate(lambda: gym.make("UCPR-v0"), CalibratingCascade.for_env(env), [31, 32, 33])
    env.close()
    np.testing.assert_allclose(r["rms_m"], pybullet.values("rms_error_m"), rtol=1e-7)
    info = {
        "n_slack": np.array([0, 0]),
        "_final_info": np.array([True, False]),
        "final_info": {"n_slack": np.array([2, 0])},
    }
    np.testing.assert_array_equal(robust.step_metric(info, "n_slack"), [2, 0])


@pytest.mark.parametrize(
    "argv", [["--seeds", "9990-10001"], ["--baselines", "lqr"], ["--num-envs", "0"]]
)
def test_baseline_robustness_refuses_bad_arguments(argv):
    with pytest.raises(SystemExit) as exc:
        _script("ucpr_baseline_robustness").main(argv)
    _refused(exc, argv[0])


@pytest.mark.parametrize("text", ["10000-10019", "4990-10009", "9-3"])
def test_identified_feedforward_refuses_held_out_or_empty_seeds(text):
    with pytest.raises(SystemExit) as exc:
        _script("ucpr_identified_feedforward").main(["--seeds", text])
    _refused(exc, "--seeds")


@pytest.mark.parametrize(
    ("argv", "flag"),
    [
        (["--seeds", "10000-10001"], "--seeds"),
        (["--offsets", "0"], "--offsets"),
        (["--offsets", "x"], "--offsets"),
        (["--base", "oracle"], "--base"),
        (["--steps", "50"], "--steps"),
    ],
)
def test_residual_offset_refuses_bad_arguments(argv, flag):
    with pytest.raises(SystemExit) as exc:
        _script("ucpr_residual_offset").main(["--seeds", "5000-5001", *argv])
    _refused(exc, flag)


def test_the_cascade_undoes_a_constant_residual(capsys):
    """What the residual probe prints is what its function measures: a constant residual
    moves the cascade's error at first and not once the integrator has caught up."""
    probe = _script("ucpr_residual_offset")
    seeds = [5000, 5001]
    none = probe.tracking_errors("cascade", seeds, [0.0, 0.0, 0.0], 150)
    pushed = probe.tracking_errors("cascade", seeds, [0.2, 0.0, 0.0], 150)
    d = abs(pushed - none)
    assert d[:10].mean() > 1e-5 and d[100:].mean() < 0.05 * d[:10].mean()
    probe.main(["--seeds", "5000-5001", "--base", "cascade", "--offsets", "0.2", "--steps", "150"])
    rows = [line for line in capsys.readouterr().out.splitlines() if line.startswith("| ")]
    assert rows[1].startswith("| none |") and rows[2].startswith("| 0.2 (first axis) |")
    first = float(rows[2].split("|")[4])
    assert first == pytest.approx(1e3 * d[:10].mean(), abs=1e-4)
