"""The native vector envs refuse a ``num_envs`` the available memory cannot hold, before
allocating, naming the bound (measured memory per sub-env × num_envs vs half the memory)."""

from __future__ import annotations

import tracemalloc

import gymnasium as gym
import pytest

import ucpr_gym  # noqa: F401 - registers the ids
from ucpr_gym import checks
from ucpr_gym.envs.masts.vector_v0 import SUB_ENV_BYTES as MASTS_BYTES
from ucpr_gym.envs.tracking.vector import SUB_ENV_BYTES as TRACKING_BYTES

AVAILABLE = 10_000_000_000


@pytest.mark.parametrize(
    ("env_id", "per_env"),
    [("UCPR-v0", TRACKING_BYTES), ("UCPR-Masts-v0", MASTS_BYTES), ("UCPR-Masts-v1", MASTS_BYTES)],
)
def test_num_envs_above_the_memory_is_refused_naming_the_bound(monkeypatch, env_id, per_env):
    monkeypatch.setattr(checks, "available_memory_bytes", lambda: AVAILABLE)
    limit = AVAILABLE // 2 // per_env

    def make(n):
        return gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point")

    tracemalloc.start()
    try:
        with pytest.raises(ValueError) as exc:
            make(1_000_000_000)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 20_000_000, peak  # the template env only (measured ~3 MB)
    assert "num_envs=1,000,000,000 needs" in str(exc.value)
    assert f"the limit here is num_envs <= {limit:,}" in str(exc.value)
    with pytest.raises(ValueError, match=f"num_envs={limit + 1:,} needs"):
        make(limit + 1)
    make(2).close()
