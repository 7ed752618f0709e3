"""The numpy actor computes SB3's deterministic MLP action (PPO's clipped mean, SAC/TQC's scaled
tanh of it); other policies keep SB3's predict."""

from __future__ import annotations

import json

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from stable_baselines3 import PPO, SAC, TD3  # noqa: E402
from torch import nn  # noqa: E402

from ucpr_gym.training.sb3.model_policy import SB3Policy  # noqa: E402
from ucpr_gym.training.sb3.numpy_actor import (  # noqa: E402
    ExportedActor,
    ObservationNormalization,
    load_actor,
    numpy_actor,
    save_actor,
)

#: Asymmetric action bounds (float32, as the env's): the scaling after tanh matters.
_BOUNDS = (np.full(1, -0.5, np.float32), np.full(1, 1.5, np.float32))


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


def _squashed_classes() -> list[type]:
    classes = [SAC]
    try:
        from sb3_contrib import TQC
    except ImportError:  # sb3-contrib (the train extra) absent: SAC only
        return classes
    return [*classes, TQC]


@pytest.mark.parametrize("cls", _squashed_classes(), ids=lambda c: c.__name__)
@pytest.mark.parametrize(
    "policy_kwargs",
    [
        {"net_arch": [64, 64], "activation_fn": nn.ReLU},
        {"net_arch": [32], "activation_fn": nn.Tanh},
        {"net_arch": []},  # a linear actor
    ],
)
def test_numpy_actor_equals_sb3_squashed_predict(cls, policy_kwargs, tmp_path):
    """SAC/TQC's deterministic action, ``tanh(mean)`` scaled to the (here asymmetric)
    bounds, to float32 rounding; and the same through the actor file."""
    env = gym.wrappers.RescaleAction(gym.make("Pendulum-v1"), *_BOUNDS)
    model = cls("MlpPolicy", env, policy_kwargs=policy_kwargs, seed=3, device="cpu", buffer_size=10)
    for p in model.policy.actor.parameters():  # weights far from the init
        p.data.normal_(0.0, 0.5)
    actor = numpy_actor(model.policy, model.action_space)
    assert actor is not None and actor.squash == "tanh"
    obs = _observations(env)
    want = np.stack([model.predict(o, deterministic=True)[0] for o in obs])
    got = np.stack([actor(o) for o in obs])
    assert got.dtype == want.dtype == np.float32 and got.shape == want.shape
    # float32 rounding in another summation order: through two 64-unit ReLU layers the mean
    # sums terms of ~15 (|mean| up to ~50), so it differs by up to ~1e-5 (measured 1.3e-5)
    np.testing.assert_allclose(got, want, rtol=0, atol=5e-5)
    saturated = (want < -0.49) | (want > 1.49)
    assert saturated.any() and (~saturated).any()  # tanh's both regimes were exercised
    space = model.observation_space
    save_actor(tmp_path, ExportedActor.of(actor, space, None))
    assert json.loads((tmp_path / "actor.json").read_text())["squash"] == "tanh"
    loaded = load_actor(tmp_path).actor
    np.testing.assert_array_equal(np.stack([loaded(o) for o in obs]), got)


def test_other_policies_run_through_sb3():
    env = gym.make("Pendulum-v1")
    td3 = TD3("MlpPolicy", env, seed=0, device="cpu", buffer_size=10)
    assert numpy_actor(td3.policy, td3.action_space) is None
    sde = SAC("MlpPolicy", env, seed=0, device="cpu", buffer_size=10, use_sde=True)
    assert numpy_actor(sde.policy, sde.action_space) is None
    elu = PPO("MlpPolicy", env, policy_kwargs={"activation_fn": nn.ELU}, seed=0, device="cpu")
    assert numpy_actor(elu.policy, elu.action_space) is None
    obs = _observations(env, 5)
    policy = SB3Policy("td3", td3)
    assert policy.actor is None
    for o in obs:
        np.testing.assert_array_equal(policy.act(o, {}), td3.predict(o, deterministic=True)[0])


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
