"""VecNormalize statistics round-trip through vecnormalize.npz and the restricted unpickler,
equal to SB3's own load; damaged, crafted or mismatched files are one-line errors that run
nothing."""

from __future__ import annotations

import os
import pickle

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("stable_baselines3")
from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize  # noqa: E402

from ucpr_gym.cli.command import CliError  # noqa: E402
from ucpr_gym.training.sb3.normalization import (  # noqa: E402
    NPZ_NAME,
    PKL_NAME,
    read_normalization,
    save_normalization,
    vec_normalize,
)


def _venv(env_id: str = "Pendulum-v1"):
    return DummyVecEnv([lambda: gym.make(env_id)])


def _trained_norm():
    norm = VecNormalize(_venv(), clip_obs=7.0, gamma=0.9)
    norm.seed(0)
    norm.reset()
    for _ in range(30):
        norm.step(np.array([[0.5]]))
    return norm


def _assert_same(a, b):
    np.testing.assert_array_equal(a.obs_rms.mean, b.obs_rms.mean)
    np.testing.assert_array_equal(a.obs_rms.var, b.obs_rms.var)
    assert a.obs_rms.count == b.obs_rms.count and a.ret_rms.count == b.ret_rms.count
    assert float(a.ret_rms.var) == float(b.ret_rms.var)
    assert (a.clip_obs, a.clip_reward, a.gamma, a.epsilon) == (
        b.clip_obs,
        b.clip_reward,
        b.gamma,
        b.epsilon,
    )
    assert (a.norm_obs, a.norm_reward) == (b.norm_obs, b.norm_reward)
    obs = np.array([[0.3, -0.2, 1.5]], dtype=np.float32)
    np.testing.assert_array_equal(a.normalize_obs(obs), b.normalize_obs(obs))


@pytest.mark.parametrize("keep_npz", [True, False])
def test_statistics_equal_sb3_load_from_npz_and_from_pickle_alone(tmp_path, keep_npz):
    norm = _trained_norm()
    save_normalization(norm, tmp_path)
    assert (tmp_path / PKL_NAME).is_file() and (tmp_path / NPZ_NAME).is_file()
    if not keep_npz:
        (tmp_path / NPZ_NAME).unlink()
    reference = VecNormalize.load(str(tmp_path / PKL_NAME), _venv())
    _assert_same(vec_normalize(_venv(), read_normalization(tmp_path)), reference)
    _assert_same(reference, norm)


def test_a_seeded_observation_space_generator_is_read_and_discarded(tmp_path):
    """A native vec env's observation space carries a seeded ``numpy.random.Generator``
    (bit generator, SeedSequence): its pickle (a checkpoint's, as scripts/validation_curve.py
    reads) gives the statistics, and no generator is built from the file."""
    norm = _trained_norm()
    norm.observation_space.seed(5)  # its pickle now holds a PCG64 generator and its seed
    save_normalization(norm, tmp_path)
    (tmp_path / NPZ_NAME).unlink()
    assert b"__generator_ctor" in (tmp_path / PKL_NAME).read_bytes()
    reference = VecNormalize.load(str(tmp_path / PKL_NAME), _venv())
    _assert_same(vec_normalize(_venv(), read_normalization(tmp_path)), reference)
    crafted = pickle.dumps(np.random.Generator(np.random.PCG64(1)))  # not a VecNormalize
    (tmp_path / PKL_NAME).write_bytes(crafted)
    with pytest.raises(CliError, match="not a VecNormalize"):
        read_normalization(tmp_path)


def test_no_statistics_is_none(tmp_path):
    assert read_normalization(tmp_path) is None


class _Shell:
    def __init__(self, marker):
        self.marker = marker

    def __reduce__(self):
        return (os.system, (f"touch {self.marker}",))


def test_crafted_pickle_runs_nothing_and_is_a_one_line_error(tmp_path):
    marker = tmp_path / "pwned"
    (tmp_path / PKL_NAME).write_bytes(pickle.dumps(_Shell(marker)))
    with pytest.raises(CliError, match="not allowed") as err:
        read_normalization(tmp_path)
    assert "\n" not in str(err.value) and not marker.exists()
    pickle.loads((tmp_path / PKL_NAME).read_bytes())  # the file would have run the command
    assert marker.exists()


@pytest.mark.parametrize("name", [PKL_NAME, NPZ_NAME])
def test_truncated_or_empty_files_are_one_line_errors(tmp_path, name):
    save_normalization(_trained_norm(), tmp_path)
    if name == PKL_NAME:
        (tmp_path / NPZ_NAME).unlink()
    data = (tmp_path / name).read_bytes()
    for cut in (data[: len(data) // 2], b""):
        (tmp_path / name).write_bytes(cut)
        with pytest.raises(CliError, match="not VecNormalize statistics") as err:
            read_normalization(tmp_path)
        assert "\n" not in str(err.value)


def test_npz_with_object_arrays_is_refused(tmp_path):
    np.savez(tmp_path / NPZ_NAME, obs_mean=np.array([_Shell(tmp_path / "x")], dtype=object))
    with pytest.raises(CliError, match="not VecNormalize statistics"):
        read_normalization(tmp_path)
    assert not (tmp_path / "x").exists()


def test_statistics_of_another_env_are_refused(tmp_path):
    save_normalization(_trained_norm(), tmp_path)
    with pytest.raises(CliError, match=r"shape \(3,\).*\(4,\)"):
        vec_normalize(_venv("CartPole-v1"), read_normalization(tmp_path))
