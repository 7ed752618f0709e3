"""An actor-critic policy whose actor reads a prefix of the observation and whose critic
reads all of it (``asymmetric_critic: true``; the observation is built by
:mod:`~ucpr_gym.training.options.privileged_vec`).

:class:`AsymmetricActorCriticPolicy` is SB3's ``ActorCriticPolicy`` (flatten, then an MLP per
head) with ``actor_inputs`` (its one extra keyword): the actor's MLP takes the first
``actor_inputs`` entries, the value MLP every entry. The actor is therefore a plain MLP of the
env's own observation, what :func:`~ucpr_gym.training.sb3.numpy_actor.numpy_actor` exports and a
robot runs; the extra entries only shape the advantages it is trained on. Importing this module
imports torch and stable-baselines3 (the ``train`` extra).
"""

from __future__ import annotations

from typing import Any

import torch
from stable_baselines3.common.policies import ActorCriticPolicy
from stable_baselines3.common.torch_layers import FlattenExtractor, MlpExtractor
from torch import nn

__all__ = ["AsymmetricActorCriticPolicy", "SlicedMlpExtractor"]


class SlicedMlpExtractor(nn.Module):
    """``MlpExtractor``'s two nets, the policy net on ``features[..., :actor_inputs]``."""

    def __init__(
        self,
        feature_dim: int,
        actor_inputs: int,
        net_arch: Any,
        activation_fn: type[nn.Module],
        device: torch.device | str = "auto",
    ):
        super().__init__()
        if not 0 < actor_inputs <= feature_dim:
            raise ValueError(f"actor_inputs must be in 1…{feature_dim}, got {actor_inputs!r}")
        actor = MlpExtractor(actor_inputs, net_arch, activation_fn, device)
        critic = MlpExtractor(feature_dim, net_arch, activation_fn, device)
        self.actor_inputs = int(actor_inputs)
        self.policy_net, self.value_net = actor.policy_net, critic.value_net
        self.latent_dim_pi, self.latent_dim_vf = actor.latent_dim_pi, critic.latent_dim_vf

    def forward(self, features: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        return self.forward_actor(features), self.forward_critic(features)

    def forward_actor(self, features: torch.Tensor) -> torch.Tensor:
        return self.policy_net(features[..., : self.actor_inputs])

    def forward_critic(self, features: torch.Tensor) -> torch.Tensor:
        return self.value_net(features)


class AsymmetricActorCriticPolicy(ActorCriticPolicy):
    """SB3's ``MlpPolicy`` with an actor that reads only the first ``actor_inputs`` entries
    of the observation (module docstring). The features extractor is shared and must be
    ``FlattenExtractor`` (the default)."""

    def __init__(self, *args: Any, actor_inputs: int, **kwargs: Any):
        self.actor_inputs = int(actor_inputs)
        extractor = kwargs.get("features_extractor_class", FlattenExtractor)
        if extractor is not FlattenExtractor or not kwargs.get("share_features_extractor", True):
            raise ValueError("AsymmetricActorCriticPolicy needs the shared FlattenExtractor")
        super().__init__(*args, **kwargs)

    def _build_mlp_extractor(self) -> None:
        self.mlp_extractor = SlicedMlpExtractor(
            self.features_dim, self.actor_inputs, self.net_arch, self.activation_fn, self.device
        )

    def _get_constructor_parameters(self) -> dict[str, Any]:
        return {**super()._get_constructor_parameters(), "actor_inputs": self.actor_inputs}
