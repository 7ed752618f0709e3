"""The numpy actor computes SB3's deterministic MLP action; other policies keep SB3's predict."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from stable_baselines3 import PPO, SAC  # noqa: E402
from torch import nn  # noqa: E402

from ucpr_gym.training.sb3.model_policy import SB3Policy  # noqa: E402
from ucpr_gym.training.sb3.numpy_actor import ObservationNormalization, numpy_actor  # noqa: E402


def _observations(env: gym.Env, n: int = 300) -> np.ndarray:
    rng = np.random.default_rng(0)
    shape = env.observation_space.shape
    # Wide enough that many actions leave the action space and are clipped.
    return (rng.standard_normal((n, *shape)) * 5.0).astype(np.float32)


@pytest.mark.parametrize(
    "policy_kwargs",
    [
        {"net_arch": [64, 64], "activation_fn": nn.Tanh},
        {"net_arch": [32], "activation_fn": nn.ReLU},
        {"net_arch": []},  # a linear actor
    ],
)
def test_numpy_actor_equals_sb3_predict(policy_kwargs):
    env = gym.make("Pendulum-v1")
    model = PPO("MlpPolicy", env, policy_kwargs=policy_kwargs, seed=3, device="cpu")
    for p in model.policy.parameters():  # weights far from the init, so that layers matter
        p.data.normal_(0.0, 0.5)
    actor = numpy_actor(model.policy, model.action_space)
    assert actor is not None
    obs = _observations(env)
    want = np.stack([model.predict(o, deterministic=True)[0] for o in obs])
    got = np.stack([actor(o) for o in obs])
    assert got.dtype == want.dtype == np.float32 and got.shape == want.shape
    np.testing.assert_allclose(got, want, rtol=0, atol=2e-6)
    clipped = np.isclose(np.abs(want), 2.0)
    assert clipped.any() and (~clipped).any()  # both regimes were exercised


def test_other_policies_run_through_sb3():
    env = gym.make("Pendulum-v1")
    sac = SAC("MlpPolicy", env, seed=0, device="cpu", buffer_size=10)
    assert numpy_actor(sac.policy, sac.action_space) is None
    elu = PPO("MlpPolicy", env, policy_kwargs={"activation_fn": nn.ELU}, seed=0, device="cpu")
    assert numpy_actor(elu.policy, elu.action_space) is None
    obs = _observations(env, 5)
    policy = SB3Policy("sac", sac)
    assert policy.actor is None
    for o in obs:
        np.testing.assert_array_equal(policy.act(o, {}), sac.predict(o, deterministic=True)[0])


def test_sb3_policy_uses_the_numpy_actor_with_normalisation():
    from types import SimpleNamespace

    env = gym.make("Pendulum-v1")
    model = PPO("MlpPolicy", env, seed=1, device="cpu")
    rms = SimpleNamespace(mean=np.array([0.5, -0.2, 1.0]), var=np.array([0.3, 2.0, 1e-3]))
    policy = SB3Policy("ppo", model, ObservationNormalization(rms.mean, rms.var, 10.0))
    assert policy.actor is not None
    for o in _observations(env, 50):
        z = policy.normalize(o)
        want = model.predict(z, deterministic=True)[0]
        np.testing.assert_allclose(policy.act(o, {}), want, rtol=0, atol=2e-6)
