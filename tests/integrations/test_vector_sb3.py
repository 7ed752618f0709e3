"""The SB3 adapter over a Gymnasium VectorEnv (same-step autoreset) equals SB3's DummyVecEnv."""

from __future__ import annotations

import subprocess
import sys

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode, SyncVectorEnv

import ucpr_gym  # noqa: F401  (registers the ids)

pytest.importorskip("stable_baselines3")

from stable_baselines3.common.monitor import Monitor  # noqa: E402
from stable_baselines3.common.vec_env import (  # noqa: E402
    DummyVecEnv,
    VecCheckNan,
    VecMonitor,
    VecNormalize,
)

from ucpr_gym.integrations.sb3.adapter import SB3VecEnvAdapter, unbatch_info  # noqa: E402

# 50-step episodes (80 s / 16 · 10 Hz) that end by the env's own truncation (with is_success)
# or, under random actions, by termination within a few steps; the registered 500-step
# TimeLimit never cuts them. The third sub-env adds a TimeLimit truncation at 7 steps.
SHORT = {"speed": 16, "control_hz": 10}
KWARGS = [SHORT, {**SHORT, "max_error_m": 0.0015}, {**SHORT, "max_episode_steps": 7}]


def _fns(kwargs_list=KWARGS):
    return [lambda kw=kw: gym.make("UCPR-v0", **kw) for kw in kwargs_list]


def _adapter(kwargs_list=KWARGS) -> SB3VecEnvAdapter:
    return SB3VecEnvAdapter(
        SyncVectorEnv(_fns(kwargs_list), autoreset_mode=AutoresetMode.SAME_STEP)
    )


def _same(a, b) -> bool:
    """Deep equality of info values (dicts, arrays, scalars), types included."""
    if isinstance(a, dict) or isinstance(b, dict):
        return (
            isinstance(a, dict)
            and isinstance(b, dict)
            and set(a) == set(b)
            and all(_same(a[k], b[k]) for k in a)
        )
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return (
            isinstance(a, np.ndarray)
            and isinstance(b, np.ndarray)
            and a.shape == b.shape
            and np.array_equal(a, b)
        )
    return type(a) is type(b) and a == b


def test_steps_equal_dummy_vec_env_over_ended_episodes():
    adapter, dummy = _adapter(), DummyVecEnv(_fns())
    assert adapter.observation_space == dummy.observation_space
    assert adapter.action_space == dummy.action_space
    assert adapter.seed(21) == dummy.seed(21)
    obs_a, obs_d = adapter.reset(), dummy.reset()
    assert obs_a.dtype == obs_d.dtype and np.array_equal(obs_a, obs_d)
    assert all(_same(x, y) for x, y in zip(adapter.reset_infos, dummy.reset_infos, strict=True))
    rng = np.random.default_rng(0)
    ends = {"terminated": 0, "env_truncated": 0, "time_limit": 0}
    for _ in range(120):
        actions = rng.uniform(-1, 1, (3, 3)).astype(np.float32)
        obs_a, rew_a, done_a, info_a = adapter.step(actions)
        obs_d, rew_d, done_d, info_d = dummy.step(actions)
        assert np.array_equal(obs_a, obs_d)
        assert rew_a.dtype == np.float32 and np.array_equal(rew_a, rew_d)
        assert done_a.dtype == bool and np.array_equal(done_a, done_d)
        for i, (ia, id_) in enumerate(zip(info_a, info_d, strict=True)):
            assert _same(ia, id_), (i, set(ia) ^ set(id_))
            if done_d[i]:
                assert np.array_equal(ia["terminal_observation"], id_["terminal_observation"])
                if id_["TimeLimit.truncated"]:
                    ends["env_truncated" if "is_success" in id_ else "time_limit"] += 1
                else:
                    ends["terminated"] += 1
        assert all(_same(x, y) for x, y in zip(adapter.reset_infos, dummy.reset_infos, strict=True))
    assert min(ends.values()) > 0, ends  # every way an episode ends was exercised
    adapter.close()
    dummy.close()


def _random_infos(rng: np.random.Generator, n: int) -> list[dict]:
    infos = []
    for i in range(n):
        info = {"x": float(rng.normal()), "k": int(i), "flag": bool(i % 2)}
        if i % 3 != 1:  # a key some sub-envs lack
            info["vec"] = rng.normal(size=3)
            info["nested"] = {"a": float(i), "b": rng.normal(size=2)}
        if i == 2:
            info["obj"] = ("only", i)
        infos.append(info)
    return infos


def test_unbatch_info_inverts_gymnasium_add_info():
    n = 5
    expected = _random_infos(np.random.default_rng(1), n)
    vec = SyncVectorEnv(_fns([SHORT]), autoreset_mode=AutoresetMode.SAME_STEP)
    vec.num_envs = n  # _add_info only reads num_envs
    batched: dict = {}
    for i, info in enumerate(expected):
        batched = vec._add_info(batched, info, i)
    vec.num_envs = 1
    vec.close()
    assert all(_same(a, b) for a, b in zip(unbatch_info(batched, n), expected, strict=True))


def test_seed_is_used_once_and_matches_single_envs():
    adapter = _adapter()
    adapter.seed(7)
    first = adapter.reset()
    for i, kw in enumerate(KWARGS):
        env = gym.make("UCPR-v0", **kw)
        np.testing.assert_array_equal(first[i], env.reset(seed=7 + i)[0])
        env.close()
    assert not np.array_equal(adapter.reset(), first)  # fresh, unseeded draws
    adapter.close()


def test_attribute_access_matches_dummy_vec_env():
    adapter, dummy = _adapter(), DummyVecEnv(_fns())
    for name in ("render_mode", "episode_steps", "dt"):
        assert adapter.get_attr(name) == dummy.get_attr(name)
    assert adapter.get_attr("episode_steps", indices=[2]) == dummy.get_attr("episode_steps", 2)
    adapter.set_attr("custom", 3, indices=1)
    assert [hasattr(e, "custom") for e in adapter.venv.envs] == [False, True, False]
    assert adapter.env_method("get_wrapper_attr", "dt", indices=[0, 2]) == [0.1, 0.1]
    for cls in (gym.wrappers.TimeLimit, Monitor):
        assert adapter.env_is_wrapped(cls) == dummy.env_is_wrapped(cls)
    assert adapter.has_attr("episode_steps") and not adapter.has_attr("no_such_attribute")
    adapter.close()
    dummy.close()


def test_bad_input_raises_clear_errors_and_changes_nothing():
    with pytest.raises(ValueError, match="gymnasium.vector.VectorEnv"):
        SB3VecEnvAdapter(gym.make("UCPR-v0"))  # type: ignore[arg-type]
    next_step = SyncVectorEnv(_fns([SHORT]))  # Gymnasium's default NEXT_STEP autoreset
    with pytest.raises(ValueError, match="SAME_STEP"):
        SB3VecEnvAdapter(next_step)
    next_step.close()
    adapter = _adapter()
    with pytest.raises(RuntimeError, match="reset"):
        adapter.step_async(np.zeros((3, 3), np.float32))
    obs = adapter.reset()
    with pytest.raises(ValueError, match=r"shape \(3, 3\).*got \(3,\)"):
        adapter.step_async(np.zeros(3, np.float32))
    with pytest.raises(RuntimeError, match="step_async"):
        adapter.step_wait()
    with pytest.raises(ValueError, match="out of range 0..2"):
        adapter.get_attr("render_mode", indices=[3])
    with pytest.raises(ValueError, match="seed must be an int"):
        adapter.seed(1.5)  # type: ignore[arg-type]
    adapter.set_options([{"planner": "cycloid"}, {}, {}])
    with pytest.raises(ValueError, match="options differ"):
        adapter.reset()
    # nothing was stepped or reset by the failed calls: the envs continue from `obs`
    dummy = DummyVecEnv(_fns())
    dummy.seed(0)
    adapter.seed(0)
    adapter.set_options(None)
    np.testing.assert_array_equal(adapter.reset(), dummy.reset())
    assert obs.shape == (3, 26)
    adapter.close()
    with pytest.raises(RuntimeError, match="closed"):
        adapter.reset()
    adapter.close()  # closing twice is harmless
    dummy.close()


def test_sanity_under_vec_check_nan():
    adapter = VecCheckNan(_adapter(), raise_exception=True)
    obs = adapter.reset()
    space = adapter.observation_space
    assert obs.shape == (3, *space.shape) and obs.dtype == space.dtype
    rng = np.random.default_rng(2)
    for _ in range(60):
        obs, rew, done, infos = adapter.step(rng.uniform(-1, 1, (3, 3)).astype(np.float32))
        assert all(space.contains(o) for o in obs)
        assert rew.shape == (3,) and done.shape == (3,) and len(infos) == 3
        for i in np.flatnonzero(done):
            assert space.contains(infos[i]["terminal_observation"])
    adapter.close()


def test_dict_observations_equal_dummy_vec_env():
    def make():
        env = gym.make("UCPR-v0", max_episode_steps=4, **SHORT)
        space = gym.spaces.Dict({"obs": env.observation_space})
        return gym.wrappers.TransformObservation(env, lambda o: {"obs": o}, space)

    adapter = SB3VecEnvAdapter(SyncVectorEnv([make, make], autoreset_mode=AutoresetMode.SAME_STEP))
    dummy = DummyVecEnv([make, make])
    adapter.seed(1)
    dummy.seed(1)
    obs_a, obs_d = adapter.reset(), dummy.reset()
    np.testing.assert_array_equal(obs_a["obs"], obs_d["obs"])
    for _ in range(4):  # the 4th step ends both episodes (TimeLimit)
        act = np.zeros((2, 3), np.float32)
        (oa, _, da, ia), (od, _, dd, id_) = adapter.step(act), dummy.step(act)
        np.testing.assert_array_equal(oa["obs"], od["obs"])
        np.testing.assert_array_equal(da, dd)
        for a, d in zip(ia, id_, strict=True):
            assert _same(a, d)  # terminal_observation included, as a dict
    assert dd.all() and isinstance(ia[0]["terminal_observation"], dict)
    adapter.close()
    dummy.close()


def test_render_equals_dummy_vec_env():
    kw = [{**SHORT, "render_mode": "rgb_array", "width": 64, "height": 48}] * 2
    adapter, dummy = _adapter(kw), DummyVecEnv(_fns(kw))
    adapter.seed(0)
    dummy.seed(0)
    adapter.reset()
    dummy.reset()
    image = adapter.render()
    assert image.shape == (96, 64, 3)  # two frames tiled in a column
    np.testing.assert_array_equal(image, dummy.render())
    adapter.close()
    dummy.close()


def test_core_package_does_not_import_sb3():
    code = (
        "import sys, gymnasium as gym, ucpr_gym\n"
        "import ucpr_gym.envs.tracking.vector, ucpr_gym.envs.masts.vector_v0\n"
        "gym.make('UCPR-v0').close()\n"
        "assert 'stable_baselines3' not in sys.modules, 'SB3 imported'\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


def test_ppo_trains_under_vec_normalize_vec_monitor_eval_callback(tmp_path):
    pytest.importorskip("torch")
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import EvalCallback

    kw = [SHORT, {**SHORT, "max_error_m": 0.0015}]
    train = VecNormalize(VecMonitor(_adapter(kw)), norm_obs=True, norm_reward=True)
    eval_env = VecNormalize(VecMonitor(_adapter([SHORT])), training=False, norm_reward=False)
    callback = EvalCallback(
        eval_env, n_eval_episodes=2, eval_freq=64, log_path=str(tmp_path), verbose=0
    )
    model = PPO("MlpPolicy", train, n_steps=64, batch_size=64, n_epochs=1, seed=0)
    model.learn(total_timesteps=256, callback=callback)
    assert model.num_timesteps == 256
    assert len(model.ep_info_buffer) > 0  # VecMonitor saw whole episodes
    assert (tmp_path / "evaluations.npz").is_file()
    assert len(callback._is_success_buffer) == 2  # is_success reached the EvalCallback
    train.save(str(tmp_path / "vecnormalize.pkl"))
    loaded = VecNormalize.load(str(tmp_path / "vecnormalize.pkl"), VecMonitor(_adapter(kw)))
    np.testing.assert_array_equal(loaded.obs_rms.mean, train.obs_rms.mean)
    np.testing.assert_array_equal(loaded.obs_rms.var, train.obs_rms.var)
    raw = np.random.default_rng(3).normal(size=(2, 26)).astype(np.float32)
    np.testing.assert_array_equal(loaded.normalize_obs(raw), train.normalize_obs(raw))
    for env in (train, eval_env, loaded):
        env.close()
