"""An env's ``spec.max_episode_steps`` that follows its kwargs.

The ids are registered without a fixed ``max_episode_steps``: the horizon depends on ``speed``,
``control_hz`` and ``n_loops`` and the environment truncates by itself after
``episode_steps``. ``gymnasium.make`` then sets ``env.unwrapped.spec`` with
``max_episode_steps=None``; this mixin fills in the env's own horizon there, so whatever reads
the spec (``TimeFeatureWrapper`` of sb3-contrib and rl-zoo3, a ``make_vec`` vector entry point)
sees the steps of the whole loop. An explicit ``gymnasium.make(id, max_episode_steps=N)`` still
adds a TimeLimit of N steps, and the wrapped ``env.spec`` then says N.
"""

from __future__ import annotations

import dataclasses

from gymnasium.envs.registration import EnvSpec

__all__ = ["SpecFollowsHorizon"]


class SpecFollowsHorizon:
    """Mixin for an env with ``episode_steps``: ``spec.max_episode_steps`` defaults to it."""

    _spec: EnvSpec | None = None

    @property
    def spec(self) -> EnvSpec | None:
        return self._spec

    @spec.setter
    def spec(self, value: EnvSpec | None) -> None:
        steps = getattr(self, "episode_steps", None)
        if value is not None and value.max_episode_steps is None and steps is not None:
            value = dataclasses.replace(value, max_episode_steps=int(steps))
        self._spec = value
