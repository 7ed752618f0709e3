"""An env's ``spec.max_episode_steps`` that follows its kwargs.

The ids are registered without a fixed ``max_episode_steps``: the horizon depends on ``speed``,
``control_hz`` and ``n_loops`` and the environment truncates by itself after
``episode_steps``. ``gymnasium.make`` then sets ``env.unwrapped.spec`` with
``max_episode_steps=None``; this mixin fills in the env's own horizon there, so whatever reads
the spec (``TimeFeatureWrapper`` of sb3-contrib and rl-zoo3, a ``make_vec`` vector entry point)
sees the ``step`` calls of the whole loop: ``horizon_steps``, the control steps
``episode_steps`` unless one ``step`` is several of them (``UCPR-Masts-v1``: one decision).
An explicit ``gymnasium.make(id, max_episode_steps=N)`` still adds a TimeLimit of N steps, and
the wrapped ``env.spec`` then says N.
"""

from __future__ import annotations

import dataclasses

from gymnasium.envs.registration import EnvSpec

__all__ = ["SpecFollowsHorizon"]


class SpecFollowsHorizon:
    """Mixin for an env with ``horizon_steps`` (default its ``episode_steps``), the number of
    ``step`` calls of a full episode: ``spec.max_episode_steps`` defaults to it."""

    _spec: EnvSpec | None = None

    @property
    def horizon_steps(self) -> int | None:
        """``step`` calls of a full episode (the env truncates itself after them)."""
        return getattr(self, "episode_steps", None)

    @property
    def spec(self) -> EnvSpec | None:
        return self._spec

    @spec.setter
    def spec(self, value: EnvSpec | None) -> None:
        steps = self.horizon_steps
        if value is not None and value.max_episode_steps is None and steps is not None:
            value = dataclasses.replace(value, max_episode_steps=int(steps))
        self._spec = value
