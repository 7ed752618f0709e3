"""``UCPR-Masts-v1``'s native vector env equals Gymnasium's SyncVectorEnv of PyBullet envs,
collisions included (an obstacle put on a cable through the reset options)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode, SyncVectorEnv

import ucpr_gym  # noqa: F401 - registers the ids
from tests.vector_equivalence import (
    OBS_ATOL,
    REW_RTOL,
    assert_make_vec_is_native,
    on_cable,
    rollout_differences,
)
from ucpr_gym.envs.masts.vector_v1 import UcprMastsV1VectorEnv

MODES = list(AutoresetMode)


#: A cable starts in an obstacle; another obstacle lies beside a second cable's start.
COLLIDING = {"obstacles": [on_cable(0), on_cable(1, 0.7, 0.012)]}


def compare(n, seed, steps, kwargs, mode=AutoresetMode.SAME_STEP, options=None, jerky=True):
    """The native vector env against a SyncVectorEnv (autoreset ``mode``) over ``steps``
    random decisions (sub-env 0's full-range): asserts they are equal; returns what the
    reference's infos counted (collisions, collision reward, episode ends) and the ends."""
    vec = UcprMastsV1VectorEnv(n, autoreset_mode=mode, **kwargs)
    ref = SyncVectorEnv(
        [lambda: gym.make("UCPR-Masts-v1", **kwargs) for _ in range(n)], autoreset_mode=mode
    )
    rng = np.random.default_rng(seed)
    actions = rng.uniform(-0.4, 0.4, (steps, n, 6))
    if jerky:
        actions[:, 0] = rng.uniform(-1, 1, (steps, 6))
    counts: dict = {}
    try:
        max_obs, max_rew, ends, failures = rollout_differences(
            vec, ref, seed, actions.astype(np.float32), options=options, counts=counts
        )
    finally:
        vec.close()
        ref.close()
    assert max_obs <= OBS_ATOL and max_rew <= REW_RTOL
    return counts, ends, failures


def test_make_vec_gives_the_native_env_with_the_single_spaces():
    assert_make_vec_is_native("UCPR-Masts-v1", 2, UcprMastsV1VectorEnv, 1000)
    vec = gym.make_vec("UCPR-Masts-v1", num_envs=2)
    try:
        assert vec.metadata["render_fps"] == 2.0
    finally:
        vec.close()


@pytest.mark.parametrize("mode", MODES, ids=[m.name for m in MODES])
def test_each_mode_with_collisions_equals_a_sync_vector_env(mode):
    """A collision at the first control step ends every first episode (terminated, not a
    success, the collision reward); the next episodes draw from the bank, end by the time
    limit and are reset as the mode says."""
    counts, ends, failures = compare(2, 3, 9, {"max_episode_steps": 4}, mode, COLLIDING)
    assert failures >= 2 and ends >= 4
    assert counts["collisions"] >= 2 and counts["collision_reward"] <= -2
    assert counts["unsuccessful_ends"] >= 2


def test_collisions_counted_over_decisions_without_termination():
    """``terminate_on_collision=False``: the cables keep touching for many control steps, the
    decision's ``n_collisions`` sums them, and at the end of the loop (40 decisions)
    ``is_success`` is False."""
    kwargs = {"terminate_on_collision": False, "split": "test"}
    counts, ends, failures = compare(2, 11, 41, kwargs, options=COLLIDING)
    assert counts["collisions"] > 10  # several per decision: the sums are compared
    assert counts["unsuccessful_ends"] >= 2 and ends >= 2


@pytest.mark.parametrize("split", ["train", "validation"])
def test_bank_draws_difficulty_decision_rate_and_previous_action(split):
    kwargs = {"difficulty": "mixed", "decision_hz": 5, "previous_action": True}
    counts, ends, _ = compare(
        3,
        5,
        8,
        {**kwargs, "split": split, "max_episode_steps": 6},
        mode=AutoresetMode.NEXT_STEP,
    )
    assert ends >= 3


def test_omitted_groups_and_a_bank_index():
    kwargs = {"omit_observation": ["target_clearance"], "max_episode_steps": 3}
    # layout 7 is a test layout: a train env replays it only when asked for (any_split)
    compare(2, 2, 4, kwargs, options={"bank_index": 7, "any_split": True})


def test_bad_input_and_keyword_errors():
    with pytest.raises(ValueError, match="num_envs"):
        UcprMastsV1VectorEnv(0)
    with pytest.raises(ValueError, match="not supported by the UCPR-Masts-v1"):
        UcprMastsV1VectorEnv(2, render_mode="rgb_array")
    # the keyword errors are the single env's: tests/envs/test_env_hostile_arguments.py
    vec = UcprMastsV1VectorEnv(2)
    try:
        with pytest.raises(RuntimeError, match="reset"):
            vec.step(np.zeros((2, 6)))
        vec.reset(seed=0)
        before = vec.bank_index.copy()
        with pytest.raises(ValueError, match=r"bank_index'\] must be an int"):
            vec.reset(seed=1, options={"bank_index": -3})
        with pytest.raises(ValueError, match="not both"):
            vec.reset(options={"bank_index": 1, "obstacles": COLLIDING["obstacles"]})
        assert vec.bank_index.tolist() == before.tolist()  # nothing changed
        a = np.zeros((2, 6))
        a[1, 4] = np.nan
        with pytest.raises(ValueError, match="sub-env 1"):
            vec.step(a)
        assert vec.k.tolist() == [0, 0]
    finally:
        vec.close()


@pytest.mark.slow
def test_sixty_seeds_with_terminations_and_collisions_equal_the_pybullet_env():
    """60 seeds (6 batches of 10 sub-envs) over whole episodes: bank layouts with full-range
    actions (terminations by collision and slack), then the colliding layout."""
    total: dict = {}
    ends = failures = 0
    for seed in range(0, 30, 10):
        counts, e, f = compare(10, seed, 45, {}, jerky=False)
        ends, failures = ends + e, failures + f
        for key, value in counts.items():
            total[key] = total.get(key, 0) + value
    for seed in range(30, 60, 10):
        counts, e, f = compare(10, seed, 12, {"terminate_on_collision": False}, options=COLLIDING)
        ends, failures = ends + e, failures + f
        for key, value in counts.items():
            total[key] = total.get(key, 0) + value
    assert ends >= 60 and failures >= 5
    assert total["collisions"] >= 30 and total["unsuccessful_ends"] >= 5


def _run(vec, actions):
    out = []
    for a in actions:
        obs, reward, terminated, truncated, _ = vec.step(a)
        out.append((obs.copy(), reward.copy(), terminated.copy(), truncated.copy()))
    return out


def _assert_same(x, y):
    for a, b in zip(x, y, strict=True):
        for u, v in zip(a, b, strict=True):
            np.testing.assert_array_equal(u, v)


def test_determinism_two_instances_after_an_episode_and_a_pickled_copy():
    """Two instances with the same seed give the same rollouts, also across an autoreset
    (the sub-envs' Generators go on); a pickled copy goes on as the original does."""
    import pickle

    actions = np.random.default_rng(0).uniform(-1, 1, (6, 2, 6)).astype(np.float32)
    one, two = (gym.make_vec("UCPR-Masts-v1", num_envs=2, max_episode_steps=3) for _ in range(2))
    try:
        one.reset(seed=4)
        two.reset(seed=4)
        _assert_same(_run(one, actions), _run(two, actions))
        copy = pickle.loads(pickle.dumps(one))
        _assert_same(_run(one, actions), _run(copy, actions))
        copy.close()
        other = gym.make_vec("UCPR-Masts-v1", num_envs=2, max_episode_steps=3)
        other.reset(seed=5)
        assert not np.array_equal(_run(other, actions)[0][0], _run(two, actions)[0][0])
        other.close()
    finally:
        one.close()
        two.close()
