"""The native vector envs in each of Gymnasium's autoreset modes, and Gymnasium's vector
wrappers on a plain ``make_vec``."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode, SyncVectorEnv
from gymnasium.wrappers import vector as vw

import ucpr_gym  # noqa: F401 - registers the ids
from tests.vector_equivalence import OBS_ATOL, REW_RTOL, rollout_differences

MODES = list(AutoresetMode)
NATIVE_IDS = ["UCPR-v0", "UCPR-Masts-v0", "UCPR-Masts-v1"]
# short episodes (time limit) and hard actions (failures) so that every mode autoresets
LIMIT = {"UCPR-v0": 25, "UCPR-Masts-v0": 12, "UCPR-Masts-v1": 3}
STEPS = {"UCPR-v0": 60, "UCPR-Masts-v0": 27, "UCPR-Masts-v1": 7}


def _actions(env_id, n, seed):
    dim = 3 if env_id == "UCPR-v0" else 6
    rng = np.random.default_rng(seed)
    a = rng.uniform(-0.3, 0.3, (STEPS[env_id], n, dim))
    a[:, 0] = np.clip(rng.uniform(-3, 3, (STEPS[env_id], dim)), -1, 1)  # sub-env 0 is jerky
    return a.astype(np.float32)


@pytest.mark.parametrize("mode", MODES, ids=[m.name for m in MODES])
@pytest.mark.parametrize("env_id", NATIVE_IDS)
def test_each_mode_equals_a_sync_vector_env_of_the_single_env(env_id, mode):
    kwargs = {"max_episode_steps": LIMIT[env_id]}
    n = 3 if env_id == "UCPR-v0" else 2
    vec = gym.make_vec(
        env_id, num_envs=n, vectorization_mode="vector_entry_point", autoreset_mode=mode, **kwargs
    )
    ref = SyncVectorEnv([lambda: gym.make(env_id, **kwargs) for _ in range(n)], autoreset_mode=mode)
    try:
        assert vec.metadata["autoreset_mode"] is mode
        max_obs, max_rew, ends, _ = rollout_differences(vec, ref, 7, _actions(env_id, n, 1))
    finally:
        vec.close()
        ref.close()
    assert ends >= n  # every sub-env ended at least once and went on
    assert max_obs <= OBS_ATOL and max_rew <= REW_RTOL


@pytest.mark.parametrize("env_id", NATIVE_IDS)
def test_default_mode_is_gymnasiums_and_a_mode_may_be_named_by_its_value(env_id):
    vec = gym.make_vec(env_id, num_envs=1)
    same = gym.make_vec(env_id, num_envs=1, autoreset_mode="SameStep")
    try:
        assert vec.metadata["autoreset_mode"] is AutoresetMode.NEXT_STEP
        assert same.metadata["autoreset_mode"] is AutoresetMode.SAME_STEP
        assert type(vec.unwrapped).metadata["autoreset_mode"] is AutoresetMode.NEXT_STEP
    finally:
        vec.close()
        same.close()
    with pytest.raises(ValueError, match=r"autoreset_mode must be one of .*got 'same_step'"):
        gym.make_vec(env_id, num_envs=1, autoreset_mode="same_step")


@pytest.mark.parametrize("env_id", NATIVE_IDS)
def test_disabled_refuses_to_step_an_ended_sub_env_until_it_is_reset(env_id):
    vec = gym.make_vec(
        env_id, num_envs=2, autoreset_mode=AutoresetMode.DISABLED, max_episode_steps=2
    )
    try:
        vec.reset(seed=0)
        a = np.zeros(vec.action_space.shape, np.float32)
        vec.step(a)
        _, _, _, truncated, _ = vec.step(a)
        assert truncated.all()
        with pytest.raises(RuntimeError, match="sub-env 0 ended .* DISABLED"):
            vec.step(a)
        vec.reset(options={"reset_mask": np.array([True, False])})
        with pytest.raises(RuntimeError, match="sub-env 1 ended"):
            vec.step(a)
        vec.reset(options={"reset_mask": np.array([False, True])})
        _, _, _, truncated, _ = vec.step(a)
        assert not truncated.any()
    finally:
        vec.close()


def _wrapped(env_id, n):
    env = gym.make_vec(env_id, num_envs=n, max_episode_steps=LIMIT[env_id])
    env = vw.RecordEpisodeStatistics(env)
    env = vw.ClipAction(env)
    env = vw.NormalizeObservation(env)
    env = vw.TransformObservation(env, lambda o: np.clip(o, -10, 10))
    env = vw.NormalizeReward(env)
    return env


class _NumericInfos(gym.vector.VectorWrapper):
    """Drops the object-array infos (the reset's planner/path strings, obstacles): Gymnasium's
    NumpyToTorch converts infos too and refuses object arrays, for a SyncVectorEnv of the
    single env as well."""

    def reset(self, **kwargs):
        obs, infos = self.env.reset(**kwargs)
        return obs, _numeric(infos)

    def step(self, actions):
        *out, infos = self.env.step(actions)
        return (*out, _numeric(infos))


def _numeric(infos):
    return {
        k: _numeric(v) if isinstance(v, dict) else v
        for k, v in infos.items()
        if isinstance(v, dict) or v.dtype != object
    }


def _run_wrapped(env, actions, as_action=lambda a: a):
    obs, infos = env.reset(seed=3)
    for a in actions:
        obs, reward, terminated, truncated, infos = env.step(as_action(a * 3))
    return obs, reward, infos


@pytest.mark.parametrize("env_id", NATIVE_IDS)
def test_gymnasiums_vector_wrappers_run_on_a_plain_make_vec(env_id):
    """RecordEpisodeStatistics, ClipAction, NormalizeObservation, TransformObservation,
    NormalizeReward and DictInfoToList, across autoresets."""
    n = 2
    env = vw.DictInfoToList(_wrapped(env_id, n))
    episodes = []
    try:
        env.reset(seed=3)
        for a in _actions(env_id, n, 2):
            obs, reward, _, _, infos = env.step(a * 3)  # ClipAction clips to the space
            assert np.isfinite(obs).all() and np.isfinite(reward).all()
            assert np.abs(obs).max() <= 10 and isinstance(infos, list) and len(infos) == n
            episodes += [info["episode"] for info in infos if "episode" in info]
    finally:
        env.close()
    assert len(episodes) >= n and all(e["l"] <= LIMIT[env_id] for e in episodes)


@pytest.mark.parametrize("env_id", NATIVE_IDS)
def test_numpy_to_torch_runs_on_a_plain_make_vec(env_id):
    torch = pytest.importorskip("torch")
    pytest.importorskip("array_api_compat")  # NumpyToTorch's dependency (the dev extra)
    env = vw.NumpyToTorch(_NumericInfos(_wrapped(env_id, 2)))
    try:
        obs, reward, infos = _run_wrapped(env, _actions(env_id, 2, 2), torch.as_tensor)
    finally:
        env.close()
    assert isinstance(obs, torch.Tensor) and obs.shape == (2, *env.single_observation_space.shape)
    assert isinstance(reward, torch.Tensor) and torch.isfinite(reward).all()
    leaves = [v for v in infos.values() if not isinstance(v, dict)]
    assert leaves and all(isinstance(v, torch.Tensor) for v in leaves)


def test_record_episode_statistics_counts_the_single_envs_returns():
    """On NEXT_STEP (the default) the wrapper's episode returns and lengths are those of
    the sub-envs' episodes: the reset step's reward 0 is not counted."""
    kwargs = {"max_episode_steps": 10}
    vec = vw.RecordEpisodeStatistics(gym.make_vec("UCPR-v0", num_envs=2, **kwargs))
    ref = vw.RecordEpisodeStatistics(
        SyncVectorEnv([lambda: gym.make("UCPR-v0", **kwargs) for _ in range(2)])
    )
    try:
        vec.reset(seed=1)
        ref.reset(seed=1)
        got = []
        for a in _actions("UCPR-v0", 2, 3)[:25]:
            vi, ri = vec.step(a)[4], ref.step(a)[4]
            assert ("episode" in vi) == ("episode" in ri)
            if "episode" in ri:
                np.testing.assert_array_equal(vi["_episode"], ri["_episode"])
                np.testing.assert_allclose(vi["episode"]["r"], ri["episode"]["r"], rtol=1e-5)
                np.testing.assert_array_equal(vi["episode"]["l"], ri["episode"]["l"])
                got.append(vi["episode"]["l"][vi["_episode"]])
        assert np.concatenate(got).tolist() == [10, 10, 10, 10]
    finally:
        vec.close()
        ref.close()
