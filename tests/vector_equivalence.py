"""Checks shared by the tests that a native vector env equals a SyncVectorEnv of single envs."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

from ucpr_gym.geometry import Sphere
from ucpr_gym.masts.mast_model import pulleys
from ucpr_gym.model.kinematics import attachment_offsets
from ucpr_gym.params import load_robot

OBS_ATOL = 1e-5
REW_RTOL = 1e-5


def on_cable(cable: int, share: float = 0.5, radius_m: float = 0.02) -> Sphere:
    """A sphere on the nominal robot's ``cable`` at the start (``share`` of the way from the
    end-effector to the pulley): every cable of every randomised robot meets it at reset."""
    robot = load_robot()
    b = np.array([0.0, 0.0, 0.3]) + attachment_offsets(robot)[cable]
    a = pulleys(robot, np.zeros(6))[cable]
    return Sphere(tuple(b + share * (a - b)), radius_m)


def assert_infos_equal(vec, ref, where=""):
    """The vector env's info dict equals the reference's: same keys, dtypes and shapes;
    booleans and integers exactly, floats to 1e-6, object arrays element by element."""
    assert set(vec) == set(ref), f"{where}: keys {sorted(set(vec) ^ set(ref))}"
    for key, r in ref.items():
        v = vec[key]
        path = f"{where}/{key}"
        if isinstance(r, dict):
            assert_infos_equal(v, r, path)
        elif r.dtype == object:
            assert v.dtype == object, path
            for x, y in zip(v, r, strict=True):
                if isinstance(y, np.ndarray):
                    np.testing.assert_allclose(x, y, atol=OBS_ATOL, err_msg=path)
                else:
                    assert x == y, path
        else:
            assert v.dtype == r.dtype and v.shape == r.shape, (path, v.dtype, r.dtype)
            if r.dtype == bool or np.issubdtype(r.dtype, np.integer):
                np.testing.assert_array_equal(v, r, err_msg=path)
            else:
                np.testing.assert_allclose(v, r, rtol=1e-6, atol=1e-7, err_msg=path)


def rollout_differences(vec, ref, seed, actions, check_infos=True, options=None, counts=None):
    """Reset ``vec`` (a native vector env) and ``ref`` (a SyncVectorEnv of the single env, in
    the same autoreset mode) with ``seed`` (and ``options``) and step both with ``actions``
    (T, N, A).

    Asserts equal terminations, truncations and (with ``check_infos``) infos at every step;
    in ``DISABLED`` mode resets the ended sub-envs of both after each step
    (``reset(options={"reset_mask": ended})``) and compares those resets too. Returns the
    largest observation and relative reward differences, the episode ends and terminations.
    ``counts`` (a dict) gets what the reference's infos hold over the rollout (see
    :func:`count_events`).
    """
    mode = ref.metadata["autoreset_mode"]
    assert vec.metadata["autoreset_mode"] == mode
    vo, vi = vec.reset(seed=seed, options=options)
    ro, ri = ref.reset(seed=seed, options=options)
    max_obs = float(np.abs(vo - ro).max())
    if check_infos:
        assert_infos_equal(vi, ri, "reset")
    max_rew = 0.0
    ends = failures = 0
    for t, a in enumerate(actions):
        vo, vr, vt, vtr, vi = vec.step(a)
        ro, rr, rt, rtr, ri = ref.step(a)
        np.testing.assert_array_equal(vt, rt, err_msg=f"terminated at step {t}")
        np.testing.assert_array_equal(vtr, rtr, err_msg=f"truncated at step {t}")
        max_obs = max(max_obs, float(np.abs(vo - ro).max()))
        max_rew = max(max_rew, float(np.max(np.abs(vr - rr) / np.maximum(np.abs(rr), 1e-9))))
        if check_infos:
            assert_infos_equal(vi, ri, f"step {t}")
        if counts is not None:
            count_events(counts, ri, len(rr))
        ended = rt | rtr
        ends += int(np.sum(ended))
        failures += int(np.sum(rt))
        if mode == AutoresetMode.DISABLED and ended.any():
            vo, vi = vec.reset(options={"reset_mask": ended.copy()})
            ro, ri = ref.reset(options={"reset_mask": ended.copy()})
            max_obs = max(max_obs, float(np.abs(vo - ro).max()))
            if check_infos:
                assert_infos_equal(vi, ri, f"reset after step {t}")
    return max_obs, max_rew, ends, failures


def count_events(counts, infos, num_envs):
    """Add a step's ``n_collisions``, collision reward terms, successful and unsuccessful
    episode ends (those of ``infos`` and of its ``final_info``) to ``counts``."""
    parts = [infos]
    if "final_info" in infos:
        parts.append(infos["final_info"])
    for part in parts:
        mask = part.get("_n_collisions", np.zeros(num_envs, dtype=bool))
        collisions = int(np.sum(part.get("n_collisions", np.zeros(num_envs))[mask]))
        counts["collisions"] = counts.get("collisions", 0) + collisions
        terms = part.get("reward_terms", {})
        if "collision" in terms:
            counts["collision_reward"] = counts.get("collision_reward", 0.0) + float(
                np.sum(terms["collision"][terms["_collision"]])
            )
        if "is_success" in part:
            done = part["_is_success"]
            counts["successes"] = counts.get("successes", 0) + int(np.sum(part["is_success"][done]))
            counts["unsuccessful_ends"] = counts.get("unsuccessful_ends", 0) + int(
                np.sum(~part["is_success"][done])
            )
    return counts


def assert_episode_rows_close(csv_a, csv_b):
    """Two ``episodes.csv`` texts have the same columns and rows: numbers to 1e-5 relative
    (1e-7 absolute), names and flags exactly."""
    rows_a = [line.split(",") for line in csv_a.splitlines()]
    rows_b = [line.split(",") for line in csv_b.splitlines()]
    assert rows_a[0] == rows_b[0] and len(rows_a) == len(rows_b)
    for a, b in zip(rows_a[1:], rows_b[1:], strict=True):
        for x, y in zip(a, b, strict=True):
            try:
                assert float(x) == pytest.approx(float(y), rel=1e-5, abs=1e-7), (x, y)
            except ValueError:
                assert x == y  # names and flags


def assert_make_vec_is_native(env_id, num_envs, native_cls, episode_steps):
    """``gym.make_vec(env_id)`` gives ``native_cls`` (NEXT_STEP autoreset, the single env's
    spaces batched, no TimeLimit) whose own loop ends episodes after ``episode_steps``."""
    vec = gym.make_vec(env_id, num_envs=num_envs)
    single = gym.make(env_id)
    try:
        assert isinstance(vec.unwrapped, native_cls)
        assert vec.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
        assert vec.single_observation_space == single.observation_space
        assert vec.single_action_space == single.action_space
        assert vec.observation_space.shape == (num_envs, *single.observation_space.shape)
        assert vec.action_space.shape == (num_envs, *single.action_space.shape)
        # no TimeLimit unless asked: the env ends its own episodes after its loop
        assert vec.unwrapped.max_episode_steps is None
        assert vec.unwrapped.episode_steps == episode_steps
    finally:
        vec.close()
        single.close()
