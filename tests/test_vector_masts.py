"""``UCPR-Masts-v0``'s native vector env equals Gymnasium's SyncVectorEnv of PyBullet envs."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode, SyncVectorEnv

import ucpr_gym  # noqa: F401 - registers the ids
from ucpr_gym.envs.masts import UcprMastsEnv
from ucpr_gym.vector.masts import UcprMastsVectorEnv

OBS_ATOL = 1e-5
REW_RTOL = 1e-5


def _assert_infos_equal(vec, ref, where=""):
    assert set(vec) == set(ref), f"{where}: keys {sorted(set(vec) ^ set(ref))}"
    for key, r in ref.items():
        v, path = vec[key], f"{where}/{key}"
        if isinstance(r, dict):
            _assert_infos_equal(v, r, path)
        elif r.dtype == object:
            for x, y in zip(v, r, strict=True):
                if isinstance(y, np.ndarray):
                    np.testing.assert_allclose(x, y, atol=OBS_ATOL, err_msg=path)
                else:
                    assert x == y, path
        else:
            assert v.dtype == r.dtype and v.shape == r.shape, (path, v.dtype, r.dtype)
            np.testing.assert_allclose(v, r, rtol=1e-6, atol=1e-7, err_msg=path)


def _compare(n, seed, steps, kwargs):
    vec = UcprMastsVectorEnv(n, **kwargs)
    ref = SyncVectorEnv(
        [lambda: gym.make("UCPR-Masts-v0", **kwargs) for _ in range(n)],
        autoreset_mode=AutoresetMode.SAME_STEP,
    )
    rng = np.random.default_rng(seed)
    try:
        vo, vi = vec.reset(seed=seed)
        ro, ri = ref.reset(seed=seed)
        np.testing.assert_allclose(vo, ro, atol=OBS_ATOL)
        _assert_infos_equal(vi, ri, "reset")
        ends = 0
        for t in range(steps):
            a = rng.uniform(-1, 1, (n, 6)).astype(np.float32)
            vo, vr, vt, vtr, vi = vec.step(a)
            ro, rr, rt, rtr, ri = ref.step(a)
            np.testing.assert_array_equal(vt, rt, err_msg=f"terminated at step {t}")
            np.testing.assert_array_equal(vtr, rtr, err_msg=f"truncated at step {t}")
            np.testing.assert_allclose(vo, ro, atol=OBS_ATOL, err_msg=f"obs at step {t}")
            np.testing.assert_allclose(vr, rr, rtol=REW_RTOL, atol=1e-9, err_msg=f"reward {t}")
            _assert_infos_equal(vi, ri, f"step {t}")
            ends += int(np.sum(rt | rtr))
        return ends
    finally:
        vec.close()
        ref.close()


def test_make_vec_gives_the_native_env_with_the_single_spaces():
    vec = gym.make_vec("UCPR-Masts-v0", num_envs=2)
    single = gym.make("UCPR-Masts-v0")
    try:
        assert isinstance(vec.unwrapped, UcprMastsVectorEnv)
        assert vec.metadata["autoreset_mode"] == AutoresetMode.SAME_STEP
        assert vec.single_observation_space == single.observation_space
        assert vec.single_action_space == single.action_space
        assert vec.unwrapped.max_episode_steps == 1000
    finally:
        vec.close()
        single.close()


def test_moving_masts_equal_the_pybullet_env_through_an_autoreset():
    ends = _compare(2, 4, 45, {"max_episode_steps": 40})
    assert ends >= 2


def test_bad_input_and_keyword_errors():
    with pytest.raises(ValueError, match="num_envs"):
        UcprMastsVectorEnv(0)
    with pytest.raises(ValueError, match="not supported"):
        UcprMastsVectorEnv(2, render_mode="rgb_array")
    for kwargs in ({"max_obstacles": 0}, {"safe_clearance_m": -1.0}):
        with pytest.raises(ValueError) as single:
            UcprMastsEnv(**kwargs)
        with pytest.raises(ValueError) as vec:
            UcprMastsVectorEnv(2, **kwargs)
        assert str(vec.value) == str(single.value)
    vec = UcprMastsVectorEnv(2)
    with pytest.raises(RuntimeError, match="reset"):
        vec.step(np.zeros((2, 6)))
    vec.reset(seed=0)
    a = np.zeros((2, 6))
    a[1, 4] = np.nan
    with pytest.raises(ValueError, match="sub-env 1"):
        vec.step(a)
    assert vec.k.tolist() == [0, 0]
    vec.close()


@pytest.mark.slow
def test_hundred_seeds_equal_the_pybullet_env():
    """100 seeds (10 sub-envs × 10 batches) over 100 steps with random mast targets."""
    ends = sum(_compare(10, seed, 100, {}) for seed in range(0, 100, 10))
    assert ends >= 1  # collisions / slack end some episodes, which then autoreset
