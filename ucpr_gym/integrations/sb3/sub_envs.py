"""Attributes and methods of the sub-envs behind :class:`~.adapter.SB3VecEnvAdapter`:
SB3's ``get_attr`` / ``set_attr`` / ``env_method`` / ``env_is_wrapped``."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
from gymnasium.vector import SyncVectorEnv, VectorWrapper
from stable_baselines3.common.env_util import is_wrapped
from stable_baselines3.common.vec_env.base_vec_env import VecEnvIndices

__all__ = ["SubEnvAccess"]


class SubEnvAccess:
    """Sub-env access of :class:`~ucpr_gym.integrations.sb3.adapter.SB3VecEnvAdapter` (see
    there)."""

    def _indices(self, indices: VecEnvIndices) -> list[int]:
        idx = list(self._get_indices(indices))
        bad = [i for i in idx if isinstance(i, bool) or not 0 <= int(i) < self.num_envs]
        if bad:
            raise ValueError(f"env index {bad[0]!r} out of range 0..{self.num_envs - 1}")
        return [int(i) for i in idx]

    def _sub_envs(self) -> list[gym.Env] | None:
        return list(self._base.envs) if isinstance(self._base, SyncVectorEnv) else None

    def _has_gym_calls(self) -> bool:
        return all(callable(getattr(self._base, m, None)) for m in ("call", "get_attr"))

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        """``attr_name`` of each selected sub-env (see the class docstring)."""
        idx = self._indices(indices)
        envs = self._sub_envs()
        if envs is not None:
            return [envs[i].get_wrapper_attr(attr_name) for i in idx]
        if self._has_gym_calls():
            values = self._base.get_attr(attr_name)
            return [values[i] for i in idx]
        return [getattr(self.venv, attr_name)] * len(idx)

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        """Set ``attr_name`` on each selected sub-env (a batched env: all of them, once)."""
        idx = self._indices(indices)
        envs = self._sub_envs()
        if envs is not None:
            for i in idx:
                setattr(envs[i], attr_name, value)
            return
        if callable(getattr(self._base, "set_attr", None)):
            values = list(self._base.get_attr(attr_name)) if len(idx) < self.num_envs else None
            new = [value if values is None or i in idx else values[i] for i in range(self.num_envs)]
            self._base.set_attr(attr_name, new)
            return
        if len(idx) != self.num_envs:
            raise ValueError(
                f"set_attr({attr_name!r}) on a batched env acts on every sub-env; "
                f"indices={indices!r} selects {len(idx)} of {self.num_envs}"
            )
        setattr(self._base, attr_name, value)

    def env_method(
        self, method_name: str, *method_args, indices: VecEnvIndices = None, **method_kwargs
    ) -> list[Any]:
        """Call ``method_name`` on each selected sub-env (see the class docstring)."""
        idx = self._indices(indices)
        envs = self._sub_envs()
        if envs is not None:
            return [
                envs[i].get_wrapper_attr(method_name)(*method_args, **method_kwargs) for i in idx
            ]
        if len(idx) != self.num_envs:
            raise ValueError(
                f"env_method({method_name!r}) on {type(self._base).__name__} calls every "
                f"sub-env; indices={indices!r} selects {len(idx)} of {self.num_envs}"
            )
        if self._has_gym_calls():
            return list(self._base.call(method_name, *method_args, **method_kwargs))
        result = getattr(self.venv, method_name)(*method_args, **method_kwargs)
        return [result] * len(idx)

    def env_is_wrapped(
        self, wrapper_class: type[gym.Wrapper], indices: VecEnvIndices = None
    ) -> list[bool]:
        """Whether each selected sub-env (or the vector env's wrapper chain) has the wrapper."""
        idx = self._indices(indices)
        envs = self._sub_envs()
        if envs is not None:
            return [is_wrapped(envs[i], wrapper_class) for i in idx]
        env, found = self.venv, False
        while isinstance(env, VectorWrapper):
            found = found or isinstance(env, wrapper_class)
            env = env.env
        return [found] * len(idx)
