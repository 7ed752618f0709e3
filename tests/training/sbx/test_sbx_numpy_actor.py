"""The numpy actor computes SBX PPO's, SAC's and TQC's deterministic MLP actions (to float32
rounding); other SBX policies (CrossQ's) keep SBX's predict."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("sbx", reason="SBX (the jax extra) is not installed")

import flax.linen as fnn  # noqa: E402
import jax  # noqa: E402
import sbx  # noqa: E402

from ucpr_gym.training.sb3.model_policy import SB3Policy  # noqa: E402
from ucpr_gym.training.sbx.numpy_actor import sbx_numpy_actor  # noqa: E402

#: Asymmetric action bounds (float32, as the env's): the scaling after tanh matters.
_BOUNDS = (np.full(1, -0.5, np.float32), np.full(1, 1.5, np.float32))


def _observations(env: gym.Env, n: int = 300) -> np.ndarray:
    rng = np.random.default_rng(0)
    # Wide enough that many actions leave the action space and are clipped.
    return (rng.standard_normal((n, *env.observation_space.shape)) * 5.0).astype(np.float32)


def _scrambled(model: sbx.PPO, seed: int) -> None:
    """Actor weights far from the init (whose last layer is near zero), so that layers matter."""
    state = model.policy.actor_state
    leaves, tree = jax.tree_util.tree_flatten(state.params)
    keys = jax.random.split(jax.random.PRNGKey(seed), len(leaves))
    new = [0.5 * jax.random.normal(k, leaf.shape) for k, leaf in zip(keys, leaves, strict=True)]
    model.policy.actor_state = state.replace(params=jax.tree_util.tree_unflatten(tree, new))


@pytest.mark.parametrize(
    "policy_kwargs",
    [
        {"net_arch": [64, 64], "activation_fn": fnn.tanh},
        {"net_arch": [32], "activation_fn": fnn.relu, "ortho_init": True},
        {"net_arch": []},  # a linear actor
    ],
)
def test_numpy_actor_equals_sbx_predict(policy_kwargs, tmp_path):
    env = gym.make("Pendulum-v1")
    model = sbx.PPO("MlpPolicy", env, policy_kwargs=policy_kwargs, seed=3)
    _scrambled(model, 7)
    model.save(tmp_path / "model.zip")  # as ucpr evaluate meets it: saved and loaded
    model = sbx.PPO.load(tmp_path / "model.zip")
    actor = sbx_numpy_actor(model.policy, model.action_space)
    assert actor is not None
    obs = _observations(env)
    want = model.predict(obs, deterministic=True)[0]
    got = np.stack([actor(o) for o in obs])
    assert got.dtype == want.dtype == np.float32 and got.shape == want.shape
    # float32 rounding: other summation orders, and XLA's tanh is a few ulp from numpy's
    # (measured 2.1e-6 through two 64-unit tanh layers of weights ~N(0, 0.5²))
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-5)
    clipped = np.isclose(np.abs(want), 2.0)
    assert clipped.any() and (~clipped).any()  # both regimes were exercised
    policy = SB3Policy("sbx", model, actor=actor)  # the policy ucpr evaluate runs
    np.testing.assert_array_equal(policy.act(obs[0], {}), got[0])


@pytest.mark.parametrize("cls", [sbx.SAC, sbx.TQC], ids=lambda c: c.__name__)
@pytest.mark.parametrize(
    "policy_kwargs",
    [
        {"net_arch": [64, 64]},  # relu, SBX's default
        {"net_arch": [32], "activation_fn": fnn.tanh},
        {"net_arch": []},  # a linear actor
    ],
)
def test_numpy_actor_equals_sbx_squashed_predict(cls, policy_kwargs, tmp_path):
    """SAC/TQC's deterministic action, ``tanh(mean)`` scaled to the (here asymmetric)
    bounds, to float32 rounding."""
    env = gym.wrappers.RescaleAction(gym.make("Pendulum-v1"), *_BOUNDS)
    model = cls("MlpPolicy", env, policy_kwargs=policy_kwargs, seed=3, buffer_size=10)
    _scrambled(model, 7)
    model.save(tmp_path / "model.zip")
    model = cls.load(tmp_path / "model.zip")
    actor = sbx_numpy_actor(model.policy, model.action_space)
    assert actor is not None and actor.squash == "tanh"
    obs = _observations(env)
    want = model.predict(obs, deterministic=True)[0]
    got = np.stack([actor(o) for o in obs])
    assert got.dtype == want.dtype == np.float32 and got.shape == want.shape
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-5)
    saturated = (want < -0.49) | (want > 1.49)
    assert saturated.any() and (~saturated).any()  # tanh's both regimes were exercised


def test_other_sbx_policies_run_through_predict():
    env = gym.make("Pendulum-v1")
    crossq = sbx.CrossQ("MlpPolicy", env, seed=0, buffer_size=10)
    assert sbx_numpy_actor(crossq.policy, crossq.action_space) is None  # batch renorm
    elu = sbx.PPO("MlpPolicy", env, policy_kwargs={"activation_fn": fnn.elu}, seed=0)
    assert sbx_numpy_actor(elu.policy, elu.action_space) is None
    policy = SB3Policy("crossq", crossq)
    assert policy.actor is None
    for o in _observations(env, 3):
        want = crossq.predict(o, deterministic=True)[0]
        np.testing.assert_array_equal(policy.act(o, {}), want)
