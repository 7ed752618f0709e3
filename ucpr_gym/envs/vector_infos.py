"""Gymnasium's vector ``infos`` (a dict of arrays with ``_key`` masks), built batch-wise.

:func:`add_batch` puts the entries of many sub-envs at once and gives exactly what
``VectorEnv._add_info`` gives when it is called for each of them in turn: a new key gets an
array of the batch (zeros of the value's dtype, or None in an object array for strings and
other objects), nested dicts recurse, and ``_key`` marks the sub-envs that set the key.
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["add_batch", "add_final_obs"]


def _empty_like(value: Any, num_envs: int) -> np.ndarray:
    """The array ``VectorEnv._add_info`` creates for a new key whose first value is ``value``."""
    if isinstance(value, np.ndarray) and value.dtype != object:
        return np.zeros((num_envs, *value.shape[1:]), dtype=value.dtype)
    return np.full(num_envs, fill_value=None, dtype=object)


def add_batch(
    infos: dict[str, Any], values: dict[str, Any], mask: np.ndarray, num_envs: int
) -> dict[str, Any]:
    """Put ``values`` (key → batch array (N, ...) or nested dict) of the sub-envs in ``mask``.

    A batch array's dtype is the one ``_add_info`` would pick for one sub-env's value:
    float64 for Python floats, int64 for ints, bool for bools, the array's for arrays, object
    for anything else (e.g. strings).
    """
    if not mask.any():
        return infos
    every = bool(mask.all())
    for key, value in values.items():
        if isinstance(value, dict):
            array = add_batch(infos.get(key, {}), value, mask, num_envs)
        else:
            array = infos.get(key)
            if array is None and every:
                array = value.copy()  # every sub-env sets it: the batch array itself
            else:
                if array is None:
                    array = _empty_like(value, num_envs)
                array[mask] = value[mask]
        key_mask = infos.get(f"_{key}", np.zeros(num_envs, dtype=np.bool_))
        key_mask |= mask
        infos[key], infos[f"_{key}"] = array, key_mask
    return infos


def add_final_obs(
    infos: dict[str, Any],
    obs: np.ndarray,
    ended: np.ndarray,
    parts: list[tuple[dict[str, Any], np.ndarray]],
) -> dict[str, Any]:
    """``final_obs`` (object array, None where not ended) and ``final_info`` of the ended
    sub-envs, with their ``_final_obs`` / ``_final_info`` masks, as SAME_STEP autoreset.

    ``parts`` are the ended step's info entries, each with the sub-envs that have them.
    """
    n = len(ended)
    final_obs = np.full(n, fill_value=None, dtype=object)
    for i in np.flatnonzero(ended):
        final_obs[i] = obs[i].copy()
    infos["final_obs"], infos["_final_obs"] = final_obs, ended.copy()
    final: dict[str, Any] = {}
    for values, mask in parts:
        add_batch(final, values, mask & ended, n)
    infos["final_info"] = final
    infos["_final_info"] = ended.copy()
    return infos
