"""The oracle's student (``ucpr_gym.training.oracle.student``): its rollouts against the
evaluation loop's, a tiny distillation into a run folder that agents.evaluate loads, bad input."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
import yaml

import ucpr_gym  # noqa: F401  (registers the ids)
from agents import evaluate as ev
from ucpr_gym.baselines.calibration import CalibratingCascade
from ucpr_gym.baselines.oracle import OracleFeedforward
from ucpr_gym.baselines.tracking import CascadeController
from ucpr_gym.cli.command import CliError
from ucpr_gym.cli.oracle_student import main
from ucpr_gym.evaluation.loop import run_episode
from ucpr_gym.training.oracle.student import DEFAULT_CONFIG, collect_student_data
from ucpr_gym.training.oracle.student import train_student as train


@pytest.fixture(scope="module")
def env():
    e = gym.make("UCPR-v0")
    yield e
    e.close()


def test_rollouts_without_student_are_the_cascade_and_a_zero_student_changes_nothing(env):
    """Without a student the cascade drives (its episode as the evaluation loop runs it); a
    student that always answers 0 is the same. Labels are oracle − cascade, within ±1."""
    x, y, ep, rms = collect_student_data(env, [123], 4)
    cascade = run_episode(env, CascadeController.for_env(env), 123)
    assert rms[0] == pytest.approx(cascade.rms_error_m, rel=1e-12)
    n = env.unwrapped.episode_steps
    assert x.shape == (n, 4 * env.observation_space.shape[0]) and y.shape == (n, 3)
    assert np.all(np.abs(y) <= 1) and np.all(ep == 0)
    assert np.abs(y).max() > 0.05  # the oracle differs from the cascade
    x0, y0, _, rms0 = collect_student_data(env, [123], 4, student=lambda s: np.zeros(3))
    np.testing.assert_array_equal(x0, x)
    np.testing.assert_array_equal(y0, y)
    assert rms0 == rms
    oracle = run_episode(env, OracleFeedforward.for_env(env), 123)
    assert oracle.rms_error_m < cascade.rms_error_m  # the headroom the labels point at
    _, y1, _, rms1 = collect_student_data(env, [123], 4, student=lambda s: np.full(3, 0.5))
    assert rms1 != rms and not np.allclose(y1, y)  # a student that acts changes the states
    # a teacher that forgets the winch vibration gives other labels on the same states
    _, yv, _, rmsv = collect_student_data(env, [123], 4, forget=("vibration",))
    assert rmsv == rms and not np.allclose(yv, y)
    # on the calibrating cascade the labels are oracle − that controller
    xc, yc, _, rmsc = collect_student_data(env, [123], 4, base="calibrating_cascade")
    calibrating = run_episode(env, CalibratingCascade.for_env(env), 123)
    assert rmsc[0] == pytest.approx(calibrating.rms_error_m, rel=1e-12)
    assert not np.allclose(yc, y)


@pytest.mark.parametrize("base", ["cascade", "calibrating_cascade"])
def test_tiny_distillation_writes_a_run_that_evaluates_as_base_plus_student(tmp_path, env, base):
    config = DEFAULT_CONFIG.with_name(
        "ppo_ucpr_student.yaml" if base == "cascade" else "ppo_ucpr_student_calibrating.yaml"
    )
    forget = () if base == "cascade" else ("vibration",)
    run = train(config, 7, 2, 1, 1, 1, tmp_path / "runs", verbose=0, teacher_forget=forget)
    assert run == tmp_path / "runs" / "student" / "UCPR-v0_1"
    for name in ("model.zip", "vecnormalize.npz", "config.yml", "command.txt", "imitation.csv"):
        assert (run / name).is_file(), name
    cfg = yaml.safe_load((run / "config.yml").read_text())
    assert (cfg["residual_on"], cfg["frame_stack"], cfg["seeds"]) == (base, 16, [7, 9])
    assert cfg["teacher_forget"] == list(forget)
    rows = (run / "imitation.csv").read_text().splitlines()
    assert len(rows) == 3 and rows[0].startswith("round,driver,samples")
    # every labelled step of the 3 episodes, and the run's seconds (the leaderboard's columns)
    samples = int(rows[-1].split(",")[2])
    assert cfg["n_timesteps_trained"] == samples == 3 * env.unwrapped.episode_steps
    assert 0 < cfg["wall_time_s"] < 600
    assert rows[1].split(",")[1] == base and rows[2].split(",")[1] == f"{base}+student"
    policy, _ = ev.load_model_policy(run, env)
    assert policy.history.n_stack == 16 and policy.base.name == base
    metrics = run_episode(env, policy, 5000)
    # it runs the whole episode as base + student (a 2-episode student is no good policy: on
    # the calibrating cascade this one slackens a cable for 5 steps)
    assert metrics.steps == env.unwrapped.episode_steps and not metrics.terminated


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--seed", "4950"], "must lie below 5000"),
        (["--seed", "-1"], "--seed must be an integer in 0…5000"),
        (["--dagger", "-1"], "--dagger must be an integer >= 0"),
        (["--lr", "nan"], "--lr must be a finite number > 0"),
        (["--teacher-forget", "vibration,noise"], "--teacher-forget: unknown knowledge group"),
    ],
)
def test_bad_arguments_exit_2_with_one_line_and_no_folder(tmp_path, capsys, args, message):
    assert main([*args, "-f", str(tmp_path / "runs")]) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1
    assert not (tmp_path / "runs").exists()


def test_a_config_that_is_not_a_residual_on_a_cascade_is_refused(tmp_path):
    raw = yaml.safe_load(DEFAULT_CONFIG.read_text())
    raw["UCPR-v0"]["residual_on"] = "pid"
    bad = tmp_path / "bad.yaml"
    bad.write_text(yaml.safe_dump(raw))
    expected = r"residual_on: one of cascade, calibrating_cascade\), got 'pid'"
    with pytest.raises(CliError, match=expected):
        train(bad, 0, 1, 0, 1, 1, tmp_path / "runs", verbose=0)
    assert not (tmp_path / "runs").exists()


def test_linear_fit_is_the_ridge_regression_and_exact_without_penalty():
    """A linear actor (net_arch []) gets the closed-form least-squares weights: a noiseless
    linear target is reproduced exactly with no penalty; a penalty shrinks the weights."""
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import DummyVecEnv

    from ucpr_gym.training.oracle.student import fit_linear_actor

    space = gym.spaces.Box(-10, 10, (5,), np.float32)
    venv = DummyVecEnv([lambda: _BoxEnv(space)])
    model = PPO("MlpPolicy", venv, n_steps=8, batch_size=8, policy_kwargs={"net_arch": []})
    rng = np.random.default_rng(1)
    x = rng.normal(size=(400, 5)).astype(np.float32)
    w, b = rng.normal(size=(5, 3)) * 0.1, np.array([0.05, -0.1, 0.2])
    y = (x @ w + b).astype(np.float32)
    val = np.arange(400) % 10 == 9
    train_mse, val_mse = fit_linear_actor(model.policy, x, y, val, ridge=0.0)
    assert train_mse < 1e-10 and val_mse < 1e-10
    np.testing.assert_allclose(model.policy.action_net.weight.detach().numpy(), w.T, atol=1e-5)
    fit_linear_actor(model.policy, x, y, val, ridge=1.0)
    shrunk = np.abs(model.policy.action_net.weight.detach().numpy()).sum()
    assert shrunk < 0.7 * np.abs(w).sum()
    venv.close()


class _BoxEnv(gym.Env):
    """A stand-in env with a Box observation (the linear fit needs only the spaces)."""

    def __init__(self, space):
        self.observation_space, self.action_space = space, gym.spaces.Box(-1, 1, (3,))

    def reset(self, *, seed=None, options=None):
        return self.observation_space.sample(), {}

    def step(self, action):
        return self.observation_space.sample(), 0.0, True, False, {}


def test_seeds_whose_episodes_overlap_or_reach_validation_are_refused_before_any_run(
    tmp_path, capsys
):
    runs = tmp_path / "runs"
    assert main(["--seeds", "0,100", "-f", str(runs)]) == 2  # 150 episodes each
    assert "runs 0 and 100 would share episode seeds (150 each)" in capsys.readouterr().err
    assert main(["--seeds", "0,4900", "-f", str(runs)]) == 2
    assert "4900…5049 must lie below 5000" in capsys.readouterr().err
    assert not runs.exists()


@pytest.mark.parametrize("quiet", [False, True])
def test_progress_bars_on_stderr_unless_no_progress(tmp_path, capsys, quiet):
    argv = ["--seed", "7", "--episodes", "2", "--dagger", "1", "--dagger-episodes", "1"]
    argv += ["--epochs", "1", "-f", str(tmp_path / "runs")]
    assert main(argv + (["--no-progress"] if quiet else [])) == 0
    captured = capsys.readouterr()
    bars = ("round 0: 100%", "2/2", "round 1: 100%")
    assert all((bar in captured.err) != quiet for bar in bars), captured.err[-300:]
    assert "100%" not in captured.out  # stdout: the round lines and the run folder only


@pytest.mark.parametrize(
    ("key", "value"), [("asymmetric_critic", True), ("randomization_curriculum", 0.5)]
)
def test_a_config_that_shapes_rl_training_is_refused(tmp_path, key, value):
    raw = yaml.safe_load(DEFAULT_CONFIG.read_text())
    raw["UCPR-v0"][key] = value
    bad = tmp_path / "bad.yaml"
    bad.write_text(yaml.safe_dump(raw))
    with pytest.raises(CliError, match=f"{key} configs cannot be distilled"):
        train(bad, 0, 1, 0, 1, 1, tmp_path / "runs", verbose=0)
    assert not (tmp_path / "runs").exists()
