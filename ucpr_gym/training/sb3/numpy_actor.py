"""The deterministic action of an SB3 MLP actor, evaluated in numpy (no torch call per step).

``model.predict(obs, deterministic=True)`` of an SB3 ``ActorCriticPolicy`` with an MLP actor
(``MlpPolicy``: flatten, ``Linear`` + ``Tanh``/``ReLU`` layers, a diagonal-Gaussian head) is
``clip(action_net(policy_net(obs)), low, high)``: the Gaussian's mean, clipped to the action
space. :class:`NumpyActor` holds those layers' weights (float32, as torch holds them) and
computes the same function with three small matrix-vector products, which is what a robot
controller would run. It matters for the compute a policy costs per decision: inside an
evaluation loop (PyBullet stepping between two calls) the 256 × 256 ``UCPR-Masts-v1`` clone
costs 0.85 ms per decision through SB3's ``predict`` and 0.084 ms in numpy, normalisation and
clipping included (``benchmarks/bench_policy_compute.py``, 20 test layouts, quiet machine). The
results agree with SB3's to float32 rounding (the products are summed in another order: ~1e-7,
tested), not bit for bit. :func:`numpy_actor` returns ``None`` for any other policy (a CNN,
a squashed or non-Gaussian head, SAC/TD3 actors), which then run through SB3.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np

__all__ = ["NumpyActor", "numpy_actor"]

_ACTIVATIONS = {"Tanh": np.tanh, "ReLU": lambda x: np.maximum(x, np.float32(0.0))}


@dataclass(frozen=True, eq=False)
class NumpyActor:
    """``clip(W_n · f(… f(W_1 · x + b_1) …) + b_n, low, high)`` with ``f`` the activation."""

    weights: tuple[np.ndarray, ...]  # (out, in) float32, one per Linear layer
    biases: tuple[np.ndarray, ...]
    activation: str
    low: np.ndarray
    high: np.ndarray

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        f = _ACTIVATIONS[self.activation]
        h = np.asarray(obs, dtype=np.float32).reshape(-1)
        for w, b in zip(self.weights[:-1], self.biases[:-1], strict=True):
            h = f(w @ h + b)
        return np.clip(self.weights[-1] @ h + self.biases[-1], self.low, self.high)


def numpy_actor(policy: Any, action_space: Any) -> NumpyActor | None:
    """The :class:`NumpyActor` of an SB3 MLP ``ActorCriticPolicy``, or ``None`` if the policy
    is of another kind (see the module docstring)."""
    # optional: stable_baselines3
    from stable_baselines3.common.distributions import DiagGaussianDistribution
    from stable_baselines3.common.policies import ActorCriticPolicy  # optional: stable_baselines3
    from stable_baselines3.common.torch_layers import (
        FlattenExtractor,
    )  # optional: stable_baselines3
    from torch import nn  # optional: torch

    if not (
        type(policy) is ActorCriticPolicy
        and isinstance(action_space, gym.spaces.Box)
        and len(action_space.shape) == 1
        and isinstance(policy.observation_space, gym.spaces.Box)
        and len(policy.observation_space.shape) == 1
        and isinstance(policy.pi_features_extractor, FlattenExtractor)
        and isinstance(policy.action_dist, DiagGaussianDistribution)
        and not policy.squash_output
        and isinstance(policy.action_net, nn.Linear)
    ):
        return None
    layers = list(policy.mlp_extractor.policy_net)
    linear = [m for m in layers if isinstance(m, nn.Linear)]
    acts = {type(m).__name__ for m in layers if not isinstance(m, nn.Linear)}
    expected = [m for lin in linear for m in (lin, None)]  # Linear, activation, Linear, …
    if len(layers) != len(expected) or any(
        isinstance(m, nn.Linear) != (e is not None) for m, e in zip(layers, expected, strict=True)
    ):
        return None
    if not acts <= set(_ACTIVATIONS) or len(acts) > 1:
        return None
    linear.append(policy.action_net)

    def array(t: Any) -> np.ndarray:
        return t.detach().cpu().numpy().astype(np.float32)

    return NumpyActor(
        tuple(array(m.weight) for m in linear),
        tuple(array(m.bias) for m in linear),
        acts.pop() if acts else "Tanh",
        action_space.low.astype(np.float32),
        action_space.high.astype(np.float32),
    )
