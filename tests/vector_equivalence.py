"""Checks shared by the tests that a native vector env equals a SyncVectorEnv of single envs."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode

OBS_ATOL = 1e-5
REW_RTOL = 1e-5


def assert_infos_equal(vec, ref, where=""):
    """The vector env's info dict equals the reference's: same keys, dtypes and shapes;
    booleans and integers exactly, floats to 1e-6, object arrays element by element."""
    assert set(vec) == set(ref), f"{where}: keys {sorted(set(vec) ^ set(ref))}"
    for key, r in ref.items():
        v = vec[key]
        path = f"{where}/{key}"
        if isinstance(r, dict):
            assert_infos_equal(v, r, path)
        elif r.dtype == object:
            assert v.dtype == object, path
            for x, y in zip(v, r, strict=True):
                if isinstance(y, np.ndarray):
                    np.testing.assert_allclose(x, y, atol=OBS_ATOL, err_msg=path)
                else:
                    assert x == y, path
        else:
            assert v.dtype == r.dtype and v.shape == r.shape, (path, v.dtype, r.dtype)
            if r.dtype == bool or np.issubdtype(r.dtype, np.integer):
                np.testing.assert_array_equal(v, r, err_msg=path)
            else:
                np.testing.assert_allclose(v, r, rtol=1e-6, atol=1e-7, err_msg=path)


def assert_make_vec_is_native(env_id, num_envs, native_cls, episode_steps):
    """``gym.make_vec(env_id)`` gives ``native_cls`` (SAME_STEP autoreset, the single env's
    spaces batched, no TimeLimit) whose own loop ends episodes after ``episode_steps``."""
    vec = gym.make_vec(env_id, num_envs=num_envs)
    single = gym.make(env_id)
    try:
        assert isinstance(vec.unwrapped, native_cls)
        assert vec.metadata["autoreset_mode"] == AutoresetMode.SAME_STEP
        assert vec.single_observation_space == single.observation_space
        assert vec.single_action_space == single.action_space
        assert vec.observation_space.shape == (num_envs, *single.observation_space.shape)
        assert vec.action_space.shape == (num_envs, *single.action_space.shape)
        # no TimeLimit unless asked: the env ends its own episodes after its loop
        assert vec.unwrapped.max_episode_steps is None
        assert vec.unwrapped.episode_steps == episode_steps
    finally:
        vec.close()
        single.close()
