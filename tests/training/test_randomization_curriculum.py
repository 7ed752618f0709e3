"""``randomization_curriculum: F``: the training envs' randomisation widens from the nominal
robot to the env's own over the first F of the run."""

from __future__ import annotations

import numpy as np
import pytest
import yaml
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import BaseCallback

import ucpr_gym  # noqa: F401  (registers the ids)
from agents import train as tr
from ucpr_gym.envs.randomization import Randomization
from ucpr_gym.errors import CliError
from ucpr_gym.settings import SensorParams
from ucpr_gym.training.options.curriculum import RandomizationCurriculum
from ucpr_gym.training.sb3.vec_envs import make_native_vec_env, native_base

FAST_ENV = {"speed": 16.0}  # 250-step episodes


def test_scaled_ranges_shrink_toward_the_nominal_robot_with_the_same_draws():
    full = Randomization()
    assert full.scaled(1.0) == full
    none = full.scaled(0.0)
    assert none.payload_scale == none.winch_lag_scale == none.sensor_noise_scale == (1.0, 1.0)
    assert none.mast_angle_offset_rad == none.vibration_amplitude_m == (0.0, 0.0)
    assert none.vibration_freq_hz == full.vibration_freq_hz
    env = ucpr_gym.envs.tracking.env.UcprTrackingEnv()
    nominal = env.nominal
    env.close()
    a, b = np.random.default_rng(4), np.random.default_rng(4)
    d_full = full.sample(nominal, SensorParams(), a)
    d_half = full.scaled(0.5).sample(nominal, SensorParams(), b)
    assert a.bit_generator.state == b.bit_generator.state  # the same random numbers consumed
    m0 = nominal.end_effector_mass_kg
    assert d_half.robot.end_effector_mass_kg / m0 == pytest.approx(
        1 + 0.5 * (d_full.robot.end_effector_mass_kg / m0 - 1)
    )
    np.testing.assert_allclose(d_half.mast_height_offset_m, 0.5 * d_full.mast_height_offset_m)
    np.testing.assert_allclose(d_half.vibration_freq_hz, d_full.vibration_freq_hz)
    for bad in (-0.1, 1.5, float("nan")):
        with pytest.raises(ValueError, match="randomization fraction must be in"):
            full.scaled(bad)


class _Record(BaseCallback):
    def __init__(self, base):
        super().__init__()
        self.base, self.seen = base, []

    def _on_step(self) -> bool:
        self.seen.append((self.num_timesteps, self.base.randomization.payload_scale))
        return True


def test_the_ranges_widen_over_the_run_and_the_first_episodes_are_nominal():
    venv = make_native_vec_env("UCPR-v0", 2, 0, FAST_ENV)
    base = native_base(venv)
    full = base.randomization
    curriculum = RandomizationCurriculum(venv, 0.5, 512)
    assert base.randomization == full.scaled(0.0)
    record = _Record(base)
    model = PPO("MlpPolicy", venv, n_steps=64, batch_size=64, n_epochs=1, seed=0)
    model.learn(512, callback=[curriculum, record])
    nominal = base.template.nominal
    steps, widths = zip(*[(t, hi - lo) for t, (lo, hi) in record.seen], strict=True)
    assert widths[0] == 0.0 and np.all(np.diff(widths) >= 0)  # never narrows
    full_width = full.payload_scale[1] - full.payload_scale[0]
    half = [w for t, w in zip(steps, widths, strict=True) if t <= 128]
    assert max(half) == pytest.approx(0.5 * full_width, abs=0.01 * full_width)
    assert widths[steps.index(256)] == pytest.approx(full_width)  # full from F of the run on
    assert base.randomization == full  # and left as configured
    first = record.seen[0]
    assert first[1] == (1.0, 1.0)
    masses = {d.robot.end_effector_mass_kg for d in base.episodes.domains}
    assert masses != {nominal.end_effector_mass_kg}  # later episodes are randomised again
    venv.close()


def test_the_first_episodes_of_a_run_draw_the_nominal_robot():
    venv = make_native_vec_env("UCPR-v0", 2, 0, FAST_ENV)
    base = native_base(venv)
    RandomizationCurriculum(venv, 0.5, 512)
    venv.reset()
    nominal = base.template.nominal
    for d in base.episodes.domains:
        assert d.robot.end_effector_mass_kg == nominal.end_effector_mass_kg
        assert np.all(d.mast_height_offset_m == 0.0) and np.all(d.vibration_amplitude_m == 0)
    venv.close()


@pytest.mark.parametrize(
    ("value", "vec_env", "message"),
    [
        (0, None, r"must be a fraction of the run in \(0, 1\], got 0"),
        (1.5, None, r"got 1.5"),
        (True, None, r"got True"),
        ("half", None, r"got 'half'"),
        (0.5, "dummy", "needs --vec-env native .*got dummy"),
    ],
)
def test_bad_values_are_refused_before_any_folder(tmp_path, value, vec_env, message):
    path = tmp_path / "ppo.yaml"
    cfg = {"n_timesteps": 64, "n_envs": 2, "n_steps": 32, "batch_size": 32}
    path.write_text(yaml.safe_dump({"UCPR-v0": {**cfg, "randomization_curriculum": value}}))
    with pytest.raises(CliError, match=message):
        tr.train(
            "UCPR-v0",
            "ppo",
            path,
            log_folder=tmp_path / "runs",
            vec_env=vec_env,
            progress_bar=False,
        )
    assert not (tmp_path / "runs").exists()


def test_a_run_records_its_curriculum(tmp_path):
    path = tmp_path / "ppo.yaml"
    cfg = {"n_timesteps": 128, "n_envs": 2, "n_steps": 32, "batch_size": 32, "n_epochs": 1}
    path.write_text(yaml.safe_dump({"UCPR-v0": {**cfg, "randomization_curriculum": 0.25}}))
    run = tr.train(
        "UCPR-v0",
        "ppo",
        path,
        log_folder=tmp_path / "runs",
        env_kwargs=FAST_ENV,
        eval_freq=0,
        progress_bar=False,
    )
    assert yaml.safe_load((run / "config.yml").read_text())["randomization_curriculum"] == 0.25


@pytest.mark.parametrize("env_id", ["UCPR-v0", "UCPR-Masts-v1"])
def test_a_batched_envs_randomization_is_its_single_envs_and_every_reset_reads_it(env_id):
    import gymnasium as gym

    venv = gym.make_vec(env_id, num_envs=2, vectorization_mode="vector_entry_point")
    base = venv.unwrapped
    assert base.randomization == Randomization()
    base.randomization = {"payload_scale": (1.1, 1.1)}  # what from_config takes
    assert getattr(base, base.SETTINGS_ENV).randomization.payload_scale == (1.1, 1.1)
    venv.reset(seed=0)
    domains = base.episodes.domains if env_id == "UCPR-v0" else base.domains
    nominal = getattr(base, base.SETTINGS_ENV).nominal.end_effector_mass_kg
    for d in domains:
        assert d.robot.end_effector_mass_kg == pytest.approx(1.1 * nominal)
    venv.close()
