"""``UCPR-Masts-v0``'s native vector env equals Gymnasium's SyncVectorEnv of PyBullet envs."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode, SyncVectorEnv

import ucpr_gym  # noqa: F401 - registers the ids
from tests.vector_equivalence import (
    OBS_ATOL,
    REW_RTOL,
    assert_make_vec_is_native,
    on_cable,
    rollout_differences,
)
from ucpr_gym.envs.masts.v0 import UcprMastsEnv
from ucpr_gym.envs.masts.vector_v0 import UcprMastsVectorEnv


def _compare(n, seed, steps, kwargs, mode=AutoresetMode.SAME_STEP, options=None, counts=None):
    """The native vector env against a SyncVectorEnv (autoreset ``mode``) over ``steps``
    random mast targets (reset with ``options``): asserts they are equal; returns the
    episode ends (``counts``: what the reference's infos counted)."""
    vec = UcprMastsVectorEnv(n, autoreset_mode=mode, **kwargs)
    ref = SyncVectorEnv(
        [lambda: gym.make("UCPR-Masts-v0", **kwargs) for _ in range(n)], autoreset_mode=mode
    )
    actions = np.random.default_rng(seed).uniform(-1, 1, (steps, n, 6)).astype(np.float32)
    try:
        max_obs, max_rew, ends, _ = rollout_differences(
            vec, ref, seed, actions, options=options, counts=counts
        )
    finally:
        vec.close()
        ref.close()
    assert max_obs <= OBS_ATOL and max_rew <= REW_RTOL
    return ends


def test_make_vec_gives_the_native_env_with_the_single_spaces():
    assert_make_vec_is_native("UCPR-Masts-v0", 2, UcprMastsVectorEnv, 1000)


def test_moving_masts_equal_the_pybullet_env_through_an_autoreset():
    ends = _compare(2, 4, 45, {"max_episode_steps": 40})
    assert ends >= 2


@pytest.mark.parametrize("terminate", [True, False])
def test_collisions_equal_the_pybullet_env(terminate):
    """An obstacle on a cable at reset: the reference really collides (terminated at once,
    or, without termination, for many steps) and the counts, the collision reward,
    the terminations and ``is_success`` are the same."""
    counts: dict = {}
    kwargs = {"terminate_on_collision": terminate, "max_episode_steps": 1000 if terminate else 30}
    options = {"obstacles": [on_cable(0)]}
    _compare(2, 6, 30, kwargs, options=options, counts=counts)
    assert counts["collisions"] >= (2 if terminate else 20)
    assert counts["collision_reward"] <= -counts["collisions"] + 1e-9
    if terminate:
        assert counts["unsuccessful_ends"] >= 2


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
