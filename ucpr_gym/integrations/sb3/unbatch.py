"""Per-sub-env rows of batched Gymnasium data for SB3: :func:`unbatch_info` splits a vector
``info`` into one dict per sub-env, :func:`copy_obs` copies an observation."""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["FINAL_KEYS", "copy_obs", "unbatch_info"]

FINAL_KEYS = ("final_obs", "_final_obs", "final_info", "_final_info")
"""The keys of a vector ``info`` that carry the last observation and info of ended episodes."""


def _column(value: Any, n: int) -> list[Any]:
    """The n per-sub-env entries of one batched info value (numpy scalars become Python's)."""
    if isinstance(value, np.ndarray):
        if value.dtype != object and value.ndim == 1:
            return value.tolist()
        return list(value.copy()) if value.dtype != object else list(value)
    return list(value)


def unbatch_info(infos: dict[str, Any], n: int) -> list[dict[str, Any]]:
    """Split a Gymnasium vector ``info`` (arrays with ``_key`` masks) into n per-sub-env dicts.

    A key ``k`` is data when its mask ``_k`` exists (entries are taken where the mask is true);
    a key without a mask is taken for every sub-env unless it is the mask of another key.
    Nested dicts (e.g. ``reward_terms``, ``episode``) are split recursively.
    """
    out: list[dict[str, Any]] = [{} for _ in range(n)]
    for key, value in infos.items():
        mask = infos.get(f"_{key}")
        if mask is None and key.startswith("_") and key[1:] in infos:
            continue  # the mask of key[1:]
        if isinstance(value, dict):
            col = unbatch_info(value, n)
        else:
            col = _column(value, n)
            if len(col) != n:
                raise ValueError(f"info[{key!r}] has {len(col)} entries, expected num_envs={n}")
        rows = range(n) if mask is None or mask.all() else np.flatnonzero(mask).tolist()
        for i in rows:
            out[i][key] = col[i]
    return out


def copy_obs(obs: Any) -> Any:
    """A copy of an observation (array, dict or tuple of arrays; batched or not)."""
    if isinstance(obs, dict):
        return {k: copy_obs(v) for k, v in obs.items()}
    if isinstance(obs, tuple):
        return tuple(copy_obs(v) for v in obs)
    return np.array(obs)
