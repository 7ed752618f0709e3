"""A learned residual on a scripted controller, for a batched (Gymnasium ``VectorEnv``) env.

:class:`ResidualOnBatchedController` is the batched twin of
:class:`ucpr_gym.envs.wrappers.ResidualOnController`: the agent's actions (N, 3) are added to
the batched controller's (:meth:`act_batch` of :mod:`ucpr_gym.baselines.tracking`), read from
the previous step's batched ``info``. The vector env must autoreset in the same step
(``AutoresetMode.SAME_STEP``): the ``info`` rows of a sub-env that ended are then its new
episode's reset info, and its controller row is reset there.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv, VectorWrapper

from ucpr_gym.envs.vector_infos import add_batch
from ucpr_gym.envs.wrappers import residual_action

__all__ = ["ResidualOnBatchedController"]


class ResidualOnBatchedController(VectorWrapper):
    """Actions ``a = clip(a_ctrl + k·a_agent, ±1)`` row by row; spaces unchanged.

    Args:
        venv: a vector env with same-step autoreset, e.g.
            ``gymnasium.make_vec("UCPR-v0", num_envs=64, autoreset_mode=AutoresetMode.SAME_STEP)``
            (the native vector envs default to ``NEXT_STEP``, which is refused).
        make_controller: builds the batched controller from ``venv`` (``num_envs`` rows,
            ``reset(mask)``, ``act_batch(obs, info)``), e.g. ``CascadeController.for_env``.
        scale: weight k of the agent's actions (> 0).

    ``infos["controller_action"]`` holds the controller's share of every row.
    """

    def __init__(
        self, venv: VectorEnv, make_controller: Callable[[VectorEnv], Any], scale: float = 1.0
    ):
        super().__init__(venv)
        mode = venv.metadata.get("autoreset_mode", AutoresetMode.NEXT_STEP)
        if mode not in (AutoresetMode.SAME_STEP, AutoresetMode.SAME_STEP.value):
            raise ValueError(
                f"venv autoreset_mode must be SAME_STEP, got {mode!r} (make_vec(..., "
                "autoreset_mode=AutoresetMode.SAME_STEP))"
            )
        if not scale > 0:
            raise ValueError(f"scale must be > 0, got {scale!r}")
        self.controller = make_controller(venv)
        if getattr(self.controller, "num_envs", None) != venv.num_envs:
            raise ValueError(
                f"the controller has {getattr(self.controller, 'num_envs', None)} rows, "
                f"the vector env {venv.num_envs} sub-envs"
            )
        self.scale = float(scale)
        self._obs: Any = None
        self._info: dict[str, Any] = {}

    def reset(self, *, seed: Any = None, options: dict[str, Any] | None = None):
        obs, infos = self.env.reset(seed=seed, options=options)
        mask = (options or {}).get("reset_mask")
        if mask is None or self._obs is None:
            self.controller.reset()
            self._obs, self._info = obs, infos
        else:  # a partial reset: only those rows restart
            self.controller.reset(mask)
            self._obs = np.where(mask[:, None], obs, self._obs)
            self._info = _merge_rows(self._info, infos, mask)
        return obs, infos

    def step(self, actions: np.ndarray):
        a = np.asarray(actions, dtype=np.float32)
        if self._obs is None:
            raise RuntimeError("call reset() before step()")
        if a.shape != self.action_space.shape or not np.all(np.isfinite(a)):
            raise ValueError(
                f"actions must be finite with shape {self.action_space.shape}, got {a!r}"
            )
        base = np.asarray(self.controller.act_batch(self._obs, self._info), dtype=np.float32)
        total = residual_action(base, a, self.scale)
        obs, rewards, terminated, truncated, infos = self.env.step(total)
        ended = np.asarray(terminated, dtype=bool) | np.asarray(truncated, dtype=bool)
        if ended.any():
            self.controller.reset(ended)
        n = self.num_envs
        add_batch(infos, {"controller_action": base}, np.ones(n, dtype=bool), n)
        self._obs, self._info = obs, infos
        return obs, rewards, terminated, truncated, infos


def _merge_rows(old: dict[str, Any], new: dict[str, Any], mask: np.ndarray) -> dict[str, Any]:
    """``old``'s batched info with the rows of ``mask`` taken from ``new`` (keys both have)."""
    out = dict(old)
    for key, value in new.items():
        prev = old.get(key)
        if (
            isinstance(value, np.ndarray)
            and isinstance(prev, np.ndarray)
            and (value.shape == prev.shape)
        ):
            merged = prev.copy()
            merged[mask] = value[mask]
            out[key] = merged
        elif prev is None:
            out[key] = value
    return out
