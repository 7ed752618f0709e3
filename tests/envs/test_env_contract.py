"""Every registered UCPR environment against the Gymnasium / SB3 conventions (docs/design.md §3).

The same contract for each id: checkers with warnings as errors, exact determinism, pickling,
vector envs, SB3's SubprocVecEnv, and no leaked PyBullet connections or memory. What is
specific to one environment lives in its own test module.
"""

from __future__ import annotations

import gc
import pickle
import subprocess
import sys
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import ucpr_gym
from ucpr_gym.geometry import Box

IDS = ucpr_gym.ENV_IDS
#: Reset options that skip the slow part of a reset (the mast scenario generator).
FAST_RESET = {
    "UCPR-v0": {},
    "UCPR-Masts-v0": {"obstacles": [Box((0.3, 0.0, 0.2), (0.03, 0.03, 0.2))]},
    "UCPR-Masts-v1": {},  # the scenario bank makes every reset fast
}


def test_every_id_is_covered():
    assert set(IDS) == set(FAST_RESET)


def _rollout(env, actions, seed):
    obs, _ = env.reset(seed=seed)
    out, rewards = [obs], []
    for a in actions:
        obs, r, term, trunc, _ = env.step(a)
        out.append(obs)
        rewards.append(r)
        if term or trunc:
            break
    return np.array(out), np.array(rewards)


def _actions(env, n, seed=0):
    shape = (n, *env.action_space.shape)
    return np.random.default_rng(seed).uniform(-1, 1, shape).astype(np.float32)


@pytest.mark.parametrize("env_id", IDS)
def test_make_without_prior_import(env_id):
    code = (
        f"import gymnasium as gym; e = gym.make('ucpr_gym:{env_id}'); e.reset(seed=0); "
        "print(e.spec.id); e.close()"
    )
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=False)
    assert res.returncode == 0 and env_id in res.stdout, res.stderr


@pytest.mark.parametrize("render_mode", [None, "rgb_array"])
@pytest.mark.parametrize("env_id", IDS)
def test_gymnasium_check_env_no_warnings(env_id, render_mode):
    # check_env's render check would open every mode, "human" too (a GUI, which needs a
    # display); rgb_array is checked by rendering a frame here.
    env = gym.make(env_id, render_mode=render_mode, width=64, height=48).unwrapped
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env, skip_render_check=True)
        if render_mode is not None:
            env.reset(seed=0)
            frame = env.render()
            assert frame.shape == (48, 64, 3) and frame.dtype == np.uint8 and frame.std() > 0
    env.close()


@pytest.mark.parametrize("env_id", IDS)
def test_sb3_check_env_no_warnings(env_id):
    from stable_baselines3.common.env_checker import check_env as sb3_check

    env = gym.make(env_id).unwrapped
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        sb3_check(env, warn=True)
    env.close()


@pytest.mark.parametrize("env_id", IDS)
def test_make_reset_step_no_passive_warning(env_id):
    env = gym.make(env_id)
    wrapper, names = env, []
    while isinstance(wrapper, gym.Wrapper):
        names.append(type(wrapper).__name__)
        wrapper = wrapper.env
    assert "PassiveEnvChecker" in names  # gym.make wraps the env in the passive checker
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        env.reset(seed=1, options=FAST_RESET[env_id])
        env.action_space.seed(1)  # random mast targets can end a v1 episode in 3 decisions
        for _ in range(3):
            _, _, terminated, truncated, _ = env.step(env.action_space.sample())
            if terminated or truncated:
                env.reset(seed=2, options=FAST_RESET[env_id])
        env.close()
    assert [str(w.message) for w in caught] == []


@pytest.mark.parametrize("env_id", IDS)
def test_determinism_two_instances_and_after_an_episode(env_id):
    a, b = gym.make(env_id), gym.make(env_id)
    actions = _actions(a, 120)
    _rollout(b, actions[:30], seed=99)  # b has a history
    oa, ra = _rollout(a, actions, seed=7)
    ob, rb = _rollout(b, actions, seed=7)
    np.testing.assert_array_equal(oa, ob)
    np.testing.assert_array_equal(ra, rb)
    oc, _ = _rollout(a, actions[:20], seed=8)
    assert not np.array_equal(oa[:21], oc)  # another seed: another episode
    a.close()
    b.close()


@pytest.mark.parametrize("env_id", IDS)
def test_pickle_round_trip(env_id):
    env = gym.make(env_id, max_episode_steps=-1)
    clone = pickle.loads(pickle.dumps(env))
    a = np.full(env.action_space.shape, 0.3, np.float32)
    o1, _ = env.reset(seed=5)
    o2, _ = clone.reset(seed=5)
    np.testing.assert_array_equal(o1, o2)
    np.testing.assert_array_equal(env.step(a)[0], clone.step(a)[0])
    env.close()
    clone.close()


@pytest.mark.parametrize("mode", ["sync", "async"])
@pytest.mark.parametrize("env_id", IDS)
def test_vector_envs_match_single(env_id, mode):
    venv = gym.make_vec(env_id, num_envs=2, vectorization_mode=mode)
    obs, _ = venv.reset(seed=[11, 12])
    single = gym.make(env_id)
    acts = _actions(single, 10, seed=1).reshape(5, 2, -1)
    for i, seed in enumerate((11, 12)):
        so, _ = single.reset(seed=seed)
        np.testing.assert_array_equal(obs[i], so)
    vobs = [venv.step(a)[0] for a in acts]
    so, _ = single.reset(seed=12)
    for k in range(5):
        so = single.step(acts[k, 1])[0]
    np.testing.assert_array_equal(vobs[-1][1], so)
    venv.close()
    single.close()


@pytest.mark.parametrize("env_id", IDS)
def test_sb3_subproc_vec_env(env_id):
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import SubprocVecEnv

    venv = make_vec_env(f"ucpr_gym:{env_id}", n_envs=2, seed=0, vec_env_cls=SubprocVecEnv)
    venv.reset()
    obs, _, _, _ = venv.step(np.zeros((2, *venv.action_space.shape), np.float32))
    assert obs.shape == (2, *venv.observation_space.shape) and np.all(np.isfinite(obs))
    venv.close()


def _open_connections() -> int:
    import pybullet

    return sum(pybullet.isConnected(physicsClientId=k) for k in range(64))


def _cycle(env_id: str, seed: int) -> None:
    env = gym.make(env_id)
    env.reset(seed=seed, options=FAST_RESET[env_id])
    env.step(np.zeros(env.action_space.shape, np.float32))
    env.close()


@pytest.mark.parametrize("env_id", IDS)
def test_make_close_cycles_leave_nothing_open(env_id):
    before = _open_connections()
    for _ in range(20):
        _cycle(env_id, 0)
    gc.collect()
    assert _open_connections() == before


@pytest.mark.slow
@pytest.mark.parametrize("env_id", IDS)
def test_leak_200_cycles_bounded_memory(env_id):
    import resource

    for k in range(200):
        _cycle(env_id, k)
        if k == 20:
            rss20 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    gc.collect()
    assert _open_connections() == 0
    assert resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - rss20 < 100_000  # < 100 MB


@pytest.mark.slow
@pytest.mark.parametrize("env_id", IDS)
def test_soak_20000_random_steps_finite(env_id):
    env = gym.make(env_id)
    env.reset(seed=0)
    for _ in range(20_000):
        obs, _, term, trunc, _ = env.step(env.action_space.sample())
        assert np.all(np.isfinite(obs))
        if term or trunc:
            env.reset()
    env.close()
