"""Gymnasium's three autoreset modes for the native vector envs, on top of one batched step.

A native vector env steps all N sub-envs at once and computes the step's observation, reward,
termination, truncation and info for every row; :class:`Autoreset` turns that into what
``SyncVectorEnv(..., autoreset_mode=mode)`` of the single env returns:

- ``NEXT_STEP`` (Gymnasium's default): a sub-env that ends returns its last observation and
  info; the next ``step`` resets it instead of stepping it (its action is ignored) and returns
  its reset observation and info with reward 0, terminated and truncated False.
- ``SAME_STEP``: a sub-env that ends is reset in the same call; the returned row is the reset
  observation, ``infos["final_obs"]`` / ``infos["final_info"]`` hold the ended step's.
- ``DISABLED``: nothing is reset; stepping a sub-env that ended before
  ``reset(options={"reset_mask": mask})`` restarted it raises ``RuntimeError``.

In ``NEXT_STEP`` the batched physics still advances the rows being reset (one step from their
last state, which the reset then overwrites); :meth:`Autoreset.begin` names those rows so the
env can keep that step harmless (valid step counters, its random draws undone).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from gymnasium.vector import AutoresetMode

from ucpr_gym.envs.vector_infos import add_batch, add_final_obs

__all__ = ["Autoreset", "check_autoreset_mode", "start_autoreset"]


def check_autoreset_mode(value: object) -> AutoresetMode:
    """``value`` as an :class:`~gymnasium.vector.AutoresetMode` (the enum or its string
    value, e.g. ``"NextStep"``, as ``SyncVectorEnv`` takes it)."""
    if isinstance(value, AutoresetMode):
        return value
    try:
        return AutoresetMode(value)
    except ValueError:
        valid = [m.name for m in AutoresetMode] + [m.value for m in AutoresetMode]
        raise ValueError(f"autoreset_mode must be one of {valid}, got {value!r}") from None


def start_autoreset(env: Any, mode: object, num_envs: int) -> None:
    """Give the native vector env ``env`` its :class:`Autoreset` (``env.autoreset``) in ``mode``
    for ``num_envs`` sub-envs, and its own ``metadata`` reporting the mode (the class's
    ``metadata`` is left as it is)."""
    env.autoreset = Autoreset(mode, num_envs)
    env.metadata = {**type(env).metadata, "autoreset_mode": env.autoreset.mode}


class Autoreset:
    """The autoreset bookkeeping of N sub-envs in one mode (see the module doc).

    Args:
        mode: an :class:`~gymnasium.vector.AutoresetMode` or its string value.
        num_envs: N.
    """

    def __init__(self, mode: object, num_envs: int):
        self.mode = check_autoreset_mode(mode)
        self.ended = np.zeros(num_envs, dtype=bool)  # ended in the last step, not yet reset

    def cleared(self, mask: np.ndarray) -> None:
        """The sub-envs of ``mask`` were reset by ``reset``: nothing pending for them."""
        self.ended &= ~mask

    def begin(self) -> np.ndarray:
        """The sub-envs this step resets instead of stepping (NEXT_STEP; else none).

        Raises:
            RuntimeError: DISABLED and a sub-env ended without being reset since.
        """
        if self.mode == AutoresetMode.DISABLED and self.ended.any():
            i = int(np.flatnonzero(self.ended)[0])
            raise RuntimeError(
                f"sub-env {i} ended in the last step and autoreset_mode is DISABLED; "
                "reset it first with reset(options={'reset_mask': mask})"
            )
        if self.mode == AutoresetMode.NEXT_STEP:
            return self.ended.copy()
        return np.zeros_like(self.ended)

    def end(
        self,
        step: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]],
        restart: np.ndarray,
        last: tuple[Callable[[], dict[str, Any]], np.ndarray],
        reset: Callable[[np.ndarray, dict[str, Any]], dict[str, Any]],
        observe: Callable[[], np.ndarray],
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        """The step's return in this mode.

        Args:
            step: ``(obs, reward, terminated, truncated, info)`` of every row as stepped
                (``info`` a dict of batch arrays); ``obs`` and ``reward`` are changed in place.
            restart: :meth:`begin`'s rows, which were stepped only to keep the batch whole.
            last: the extra info entries of an episode's last step (a function, called only when
                a row ended: e.g. the episode summary) and the rows that would have them.
            reset: ``reset(mask, {})`` resets the rows of ``mask`` (no seed, no options) and
                returns their reset info.
            observe: the current observation of every row (after ``reset``).
        """
        obs, reward, terminated, truncated, info = step
        n = len(obs)
        live = ~restart
        if restart.any():
            restart_info = reset(restart, {})
            obs[restart] = observe()[restart]
            reward[restart] = 0.0
            terminated, truncated = terminated & live, truncated & live
        ended = terminated | truncated
        parts = [(info, live)]
        if ended.any():
            parts.append((last[0](), last[1] & ended))
        if self.mode == AutoresetMode.SAME_STEP:
            infos = add_batch({}, info, ~ended, n)
            if ended.any():
                add_final_obs(infos, obs, ended, parts)
                add_batch(infos, reset(ended, {}), ended, n)
                obs[ended] = observe()[ended]
            return obs, reward, terminated, truncated, infos
        infos = {}
        for values, mask in parts:
            add_batch(infos, values, mask, n)
        if restart.any():
            add_batch(infos, restart_info, restart, n)
        self.ended = ended.copy()
        return obs, reward, terminated, truncated, infos
