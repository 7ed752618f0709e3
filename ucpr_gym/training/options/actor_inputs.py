"""The deployable part of an asymmetric actor's file: the actor reads a prefix of the
training observation (the env's own), so its file keeps only those entries' bounds and
normalisation statistics. Pure numpy (no SB3)."""

from __future__ import annotations

from ucpr_gym.training.sb3.numpy_actor import ExportedActor, ObservationNormalization

__all__ = ["deployable"]


def deployable(exported: ExportedActor, observation_size: int | None) -> ExportedActor:
    """The actor file of an asymmetric run: the actor's own inputs only (the first
    ``observation_size`` entries of the training observation and their statistics);
    ``exported`` unchanged when ``observation_size`` is None (a symmetric run)."""
    if observation_size is None:
        return exported
    d = int(observation_size)
    if exported.actor.weights[0].shape[1] != d:
        raise ValueError(f"the actor reads {exported.actor.weights[0].shape[1]} entries, not {d}")
    norm = exported.normalization
    if norm is not None:
        norm = ObservationNormalization(norm.mean[:d], norm.var[:d], norm.clip_obs, norm.epsilon)
    low, high = exported.observation_low[:d], exported.observation_high[:d]
    return ExportedActor(exported.actor, low, high, norm)
