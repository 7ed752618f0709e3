"""``asymmetric_critic: true`` (an agent config's key): the training observation with the
episode's draw appended, for a critic that reads it and an actor that does not.

:class:`PrivilegedObservation` wraps the SB3 VecEnv of ``UCPR-v0``'s batched backend
(``--vec-env native``; after any frame stack, before ``VecNormalize``) and appends
:func:`~ucpr_gym.envs.tracking.privileged.privileged_features` of each robot's draw to its
observation: the returned observation gets the draw of the episode it belongs to (a robot that
ended in the step is already in its next episode) and ``terminal_observation`` that of the
episode that ended, so that PPO's bootstrap of a truncated episode reads the right draw. The
policy (:class:`~ucpr_gym.training.options.asymmetric_policy.AsymmetricActorCriticPolicy`) gives
its actor only the first ``observation_size`` entries; the deployable actor file holds just
those (:func:`~ucpr_gym.training.options.actor_inputs.deployable`), and ``ucpr evaluate`` runs it
on the env's own observation.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from gymnasium import spaces
from stable_baselines3.common.vec_env import VecEnvWrapper

from ucpr_gym.envs.tracking.privileged import (
    N_PRIVILEGED,
    PrivilegedFeatures,
    privileged_features,
)
from ucpr_gym.envs.tracking.vector import UcprTrackingVectorEnv
from ucpr_gym.errors import CliError
from ucpr_gym.training.options.actor_inputs import deployable
from ucpr_gym.training.sb3.native_vec import NATIVE
from ucpr_gym.training.sb3.normalization import NormStats, observation_normalization
from ucpr_gym.training.sb3.numpy_actor import ExportedActor, numpy_actor, save_actor
from ucpr_gym.training.sb3.vec_envs import native_base

__all__ = [
    "PrivilegedObservation",
    "batched_tracking_env",
    "check_asymmetric",
    "save_asymmetric_actor",
]


def check_asymmetric(
    value: Any, algo: str, env_id: str, vec_env: str, policy: Any, where: str
) -> bool:
    """The config's ``asymmetric_critic`` as a bool; CliError (one line, before any folder
    exists) where it cannot apply: not a bool, not PPO, not UCPR-v0 on ``--vec-env native``,
    or a policy other than ``MlpPolicy``."""
    if not isinstance(value, bool):
        raise CliError(f"{where}: asymmetric_critic must be true or false, got {value!r}")
    if not value:
        return False
    if algo != "ppo":
        raise CliError(f"{where}: asymmetric_critic is for ppo (a value function), not {algo}")
    if env_id != "UCPR-v0" or vec_env != NATIVE:
        raise CliError(
            f"{where}: asymmetric_critic needs UCPR-v0 on --vec-env native, "
            f"got {env_id} on {vec_env}"
        )
    if policy != "MlpPolicy":
        raise CliError(f"{where}: asymmetric_critic needs policy MlpPolicy, got {policy!r}")
    return True


def save_asymmetric_actor(folder: Path, model: Any, stats: NormStats | None) -> ExportedActor:
    """Write the deployable actor file of the in-memory asymmetric PPO ``model`` into
    ``folder`` (the actor's inputs only, with their statistics from ``stats``)."""
    actor = numpy_actor(model.policy, model.action_space)
    if actor is None:
        raise CliError(f"{folder}: the asymmetric policy's actor is not an MLP actor file")
    exported = ExportedActor.of(actor, model.observation_space, observation_normalization(stats))
    exported = deployable(exported, model.policy.actor_inputs)
    save_actor(folder, exported)
    return exported


def batched_tracking_env(venv: Any) -> UcprTrackingVectorEnv:
    """The ``UCPR-v0`` batched env under the SB3 wrappers of ``venv``; CliError if there is
    none (another env id, or a dummy/subproc vec env)."""
    base = native_base(venv)
    if not isinstance(base, UcprTrackingVectorEnv):
        raise CliError(
            "asymmetric_critic: needs UCPR-v0 on its batched backend (--vec-env native), "
            f"got {type(base or venv).__name__}"
        )
    return base


class PrivilegedObservation(VecEnvWrapper):
    """The observation of ``venv`` (a Box of shape ``(d,)``) followed by the draw's
    ``N_PRIVILEGED`` features (module docstring); everything else passes through."""

    def __init__(self, venv: Any):
        self._base = batched_tracking_env(venv)
        space = venv.observation_space
        if not isinstance(space, spaces.Box) or len(space.shape) != 1:
            raise CliError(f"asymmetric_critic: needs a flat Box observation, got {space}")
        self.observation_size = int(space.shape[0])
        inf = np.full(N_PRIVILEGED, np.inf, dtype=np.float32)
        low = np.concatenate([space.low.astype(np.float32), -inf])
        high = np.concatenate([space.high.astype(np.float32), inf])
        super().__init__(venv, observation_space=spaces.Box(low, high, dtype=np.float32))
        self._cache = PrivilegedFeatures(self._base.template.nominal, venv.num_envs)

    def _features(self, domains: list[Any], k: np.ndarray) -> np.ndarray:
        return self._cache(domains, np.asarray(k) * self._base.dt)

    def reset(self) -> np.ndarray:
        obs = self.venv.reset()
        eps = self._base.episodes
        return np.concatenate([obs, self._features(list(eps.domains), eps.k)], axis=1)

    def step_wait(self):
        eps = self._base.episodes
        before, k_before = list(eps.domains), eps.k.copy()
        obs, rewards, dones, infos = self.venv.step_wait()
        dt = self._base.dt
        obs = np.concatenate([obs, self._features(list(eps.domains), eps.k)], axis=1)
        for i in np.flatnonzero(dones):
            final = infos[i].get("terminal_observation")
            if final is not None:  # the ended episode's draw, at its last step
                extra = privileged_features(
                    [before[i]], self._base.template.nominal, (k_before[i : i + 1] + 1) * dt
                )[0]
                infos[i]["terminal_observation"] = np.concatenate([final, extra])
        return obs, rewards, dones, infos
