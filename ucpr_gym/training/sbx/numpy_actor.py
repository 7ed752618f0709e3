"""The deterministic action of an SBX PPO, SAC or TQC MLP actor, as the numpy
:class:`~ucpr_gym.training.sb3.numpy_actor.NumpyActor` SB3's MLP actors run as.

SBX's PPO actor (``sbx.ppo.policies.Actor``: flatten, ``Dense`` + activation layers, a
``Dense`` mean and a state-independent ``log_std``) has as its deterministic action the mean of
its diagonal Gaussian, which ``model.predict(obs, deterministic=True)`` clips to the action
space: the function :class:`NumpyActor` computes. Flax stores a ``Dense`` kernel as
``(in, out)``; the actor holds its transpose, float32. SAC's and TQC's actor
(``sbx.common.policies.SquashedGaussianActor``: the same layers, then a ``Dense`` mean and a
``Dense`` log-std of a tanh-squashed Gaussian) has as deterministic action ``tanh(mean)``
scaled to the action bounds: the ``squash="tanh"`` :class:`NumpyActor` (the log-std layer is
dropped). The results agree with SBX's ``predict`` to float32 rounding (tested).
:func:`sbx_numpy_actor` returns ``None`` for any other policy — CrossQ's batch-renormalised
actor, SimBa's residual ones, a CNN, an activation other than tanh/ReLU, discrete actions —
which then run through ``predict``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from sbx.common.policies import SquashedGaussianActor  # optional: sbx
from sbx.ppo.policies import Actor, PPOPolicy  # optional: sbx
from sbx.sac.policies import SACPolicy  # optional: sbx
from sbx.tqc.policies import TQCPolicy  # optional: sbx

from ucpr_gym.training.sb3.normalization import NormStats, observation_normalization
from ucpr_gym.training.sb3.numpy_actor import ACTIVATIONS, ExportedActor, NumpyActor, save_actor

__all__ = ["save_sbx_actor", "sbx_numpy_actor"]

#: A loaded model's activation is a copy (SB3 saves it with cloudpickle), so it is recognised
#: by its values on this probe against the numpy actor's ``ACTIVATIONS``, not by identity.
_PROBE = np.linspace(-3.0, 3.0, 13, dtype=np.float32)


def _activation_name(fn: Any) -> str | None:
    """``tanh`` or ``relu`` if ``fn`` computes it (to float32 rounding on a probe), else None."""
    try:
        values = np.asarray(fn(_PROBE), dtype=np.float32)
    except Exception:  # not a function of an array
        return None
    for name, ref in ACTIVATIONS.items():
        if values.shape == _PROBE.shape and np.allclose(values, ref(_PROBE), rtol=0, atol=1e-6):
            return name
    return None


def sbx_numpy_actor(policy: Any, action_space: Any) -> NumpyActor | None:
    """The :class:`NumpyActor` of an SBX PPO MLP policy or SAC/TQC MLP actor, or ``None`` if
    the policy is of another kind (see the module docstring)."""
    activation = _activation_name(getattr(policy, "activation_fn", None))
    if not (
        policy.features_extractor_class is None
        and activation is not None
        and isinstance(action_space, gym.spaces.Box)
        and len(action_space.shape) == 1
        and isinstance(policy.observation_space, gym.spaces.Box)
        and len(policy.observation_space.shape) == 1
    ):
        return None
    n = len(policy.net_arch_pi) + 1  # hidden layers and the mean
    actor = getattr(policy, "actor", None)
    if type(policy) is PPOPolicy and type(actor) is Actor:
        squash, extra = None, {"log_std"}
        ok = actor.num_discrete_choices is None
    elif type(policy) in (SACPolicy, TQCPolicy) and type(actor) is SquashedGaussianActor:
        squash, extra = "tanh", {f"Dense_{n}"}  # the log-std layer
        ok = bool(np.all(np.isfinite(action_space.low) & np.isfinite(action_space.high)))
    else:
        return None
    params = policy.actor_state.params["params"]
    names = [f"Dense_{k}" for k in range(n)]
    if not ok or set(params) != {*names, *extra}:
        return None

    def array(a: Any) -> np.ndarray:
        return np.asarray(a, dtype=np.float32)

    return NumpyActor(
        tuple(array(params[n]["kernel"]).T.copy() for n in names),
        tuple(array(params[n]["bias"]) for n in names),
        activation,
        action_space.low.astype(np.float32),
        action_space.high.astype(np.float32),
        squash,
    )


def save_sbx_actor(folder: Path, model: Any, stats: NormStats | None) -> ExportedActor | None:
    """Write the actor file (``actor.json`` + ``actor.npz``) of the in-memory SBX ``model``
    into ``folder``, with the observation normalisation of ``stats`` (the run's VecNormalize,
    ``None`` without), and return it; ``None`` (nothing written) for a policy
    :func:`sbx_numpy_actor` does not express. ``ucpr train --framework sbx`` calls it beside
    the model.zip, so ``ucpr evaluate`` runs the run with nothing unpickled."""
    actor = sbx_numpy_actor(model.policy, model.action_space)
    if actor is None:
        return None
    norm = observation_normalization(stats)
    exported = ExportedActor.of(actor, model.observation_space, norm)
    save_actor(folder, exported)
    return exported
