"""The batched task functions: a batch equals its rows, and the action scalings invert."""

from __future__ import annotations

import numpy as np
import pytest

from ucpr_gym.baselines import CascadeController, FeedbackController
from ucpr_gym.envs import episode, rewards
from ucpr_gym.envs.masts.feedforward import obstacle_features
from ucpr_gym.envs.masts.task_v0 import (
    OBSTACLE_CENTRE_SCALE_M,
    action_for_targets,
    targets_from_action,
)
from ucpr_gym.envs.masts.v0 import UcprMastsEnv
from ucpr_gym.envs.tracking.env import UcprTrackingEnv
from ucpr_gym.envs.tracking.task import action_for_correction, next_correction
from ucpr_gym.geometry import Box

N = 7
OBSTACLE = Box((0.3, 0.0, 0.2), (0.03, 0.03, 0.2))


def _rows_equal(batched, per_row):
    """``batched`` (N, ...) equals the stacked per-row results exactly."""
    np.testing.assert_array_equal(np.asarray(batched), np.stack([np.asarray(r) for r in per_row]))


@pytest.fixture(scope="module")
def tracking_env():
    env = UcprTrackingEnv(lookahead_s=(0.1, 0.3))
    yield env
    env.close()


@pytest.fixture(scope="module")
def masts_env():
    env = UcprMastsEnv(max_obstacles=2)
    yield env
    env.close()


def test_reward_terms_batch_equals_rows(rng):
    t = rng.uniform(-2, 12, (N, 3))
    a, b = rng.uniform(-1, 1, (2, N, 6))
    d = np.where(rng.random(N) < 0.3, np.inf, rng.uniform(-0.01, 0.05, N))
    n = rng.integers(0, 4, N)
    term = rng.random(N) < 0.5
    cases = [
        (rewards.tracking, (d.clip(0, 1), 0.005)),
        (rewards.tension_margin, (t, 5.0)),
        (rewards.slack, (n,)),
        (rewards.tension_smoothness, (t * 10, 50.0)),
        (rewards.action_smoothness, (a, b)),
        (rewards.clearance, (d, 0.03)),
        (rewards.collision, (n,)),
        (rewards.mast_effort, (a, np.full(6, 0.01))),
        (rewards.failure, (term,)),
    ]
    for fn, args in cases:
        rows = [
            fn(*[x[i] if isinstance(x, np.ndarray) and x.shape[:1] == (N,) else x for x in args])
            for i in range(N)
        ]
        _rows_equal(fn(*args), rows)
        assert fn(*args).shape == (N,)
    assert rewards.clearance(np.inf, 0.03) == 0.0 and rewards.failure(np.array(True)) == -1.0


def test_episode_rules():
    run = episode.next_slack_run(np.array([0, 2, 5]), np.array([1, 0, 3]))
    np.testing.assert_array_equal(run, [1, 0, 6])
    over = np.array([[False, False, False], [False, True, False], [False, False, False]])
    failed = episode.failed(over, np.array([4, 0, 5]), 5, np.array([0.01, 0.0, 0.0]), 0.05)
    np.testing.assert_array_equal(failed, [False, True, True])
    np.testing.assert_array_equal(
        episode.truncated(np.array([9, 10, 10]), 10, np.array([False, False, True])),
        [False, True, False],
    )
    assert episode.tracking_error(np.array([3.0, 0, 0]), np.array([0, 4.0, 0])) == 5.0
    np.testing.assert_array_equal(episode.slack_count(over), [0, 1, 0])


def test_tracking_task_batch_equals_rows(tracking_env, rng):
    task = tracking_env.task
    h = len(task.lookahead_s)
    p, pb, pr, prb = rng.normal(0, 0.3, (4, N, 3))
    ahead = rng.normal(0, 0.3, (N, h, 3))
    tension, rest, rest_ref = rng.uniform(1, 30, (3, N, 3))
    act, corr = rng.uniform(-1, 1, (2, N, 3))
    corr *= task.max_correction_m
    t_s = rng.uniform(0, 30, N)
    args = (p, pb, pr, prb, ahead, tension, rest, rest_ref, act, corr, t_s)
    obs = task.observation(*args)
    assert obs.shape == (N, task.layout.size) and obs.dtype == np.float32
    _rows_equal(obs, [task.observation(*(x[i] for x in args)) for i in range(N)])
    vec = rng.normal(0, 1, (N, 3, 3))
    length, stretch = rng.uniform(0.5, 1.5, (2, N, 3))
    wargs = (rest, vec, length, stretch, corr)
    _rows_equal(
        task.winch_command(*wargs), [task.winch_command(*(x[i] for x in wargs)) for i in range(N)]
    )
    err = rng.uniform(0, 0.1, N)
    n_slack = rng.integers(0, 3, N)
    targs = (err, tension, tension * 5, n_slack, act, corr)
    terms = task.reward_terms(*targs)
    over = rng.random((N, 3)) < 0.1
    run = rng.integers(0, 8, N)
    done = task.terminated(over, run, err)
    reward, terms = task.reward(terms, done)
    for i in range(N):
        row_terms = task.reward_terms(*(x[i] for x in targs))
        row_done = task.terminated(over[i], run[i], err[i])
        row_reward, row_terms = task.reward(row_terms, row_done)
        assert row_done == done[i] and row_reward == reward[i]
        assert all(row_terms[k] == terms[k][i] for k in terms)


def test_masts_task_batch_equals_rows(masts_env, rng):
    task = masts_env.task
    h = len(task.lookahead_s)
    p, pr = rng.normal(0, 0.3, (2, N, 3))
    ahead = rng.normal(0, 0.3, (N, h, 3))
    masts, prev = rng.uniform(-0.5, 0.5, (2, N, 6))
    act = rng.uniform(-1, 1, (N, 6))
    feats = np.stack([obstacle_features([OBSTACLE], 2)] * N) * rng.uniform(0.5, 1.5, (N, 1, 1))
    clear = np.where(rng.random((N, 3)) < 0.2, np.inf, rng.uniform(0, 2, (N, 3)))
    tension = rng.uniform(1, 30, (N, 3))
    k = rng.integers(0, 1000, N)
    args = (p, pr, ahead, masts, prev, act, feats, clear, tension, k)
    obs = task.observation(*args)
    assert obs.shape == (N, task.layout.size)
    _rows_equal(obs, [task.observation(*(x[i] for x in args)) for i in range(N)])
    _rows_equal(task.targets(act), [task.targets(a) for a in act])
    offset = rng.normal(0, 0.01, (N, 6))
    _rows_equal(
        task.sim_targets(masts, offset),
        [task.sim_targets(m, o) for m, o in zip(masts, offset, strict=True)],
    )
    d, err = rng.uniform(0, 0.1, (2, N))
    n_coll = rng.integers(0, 2, N)
    rargs = (d, n_coll, err, tension, masts * 0.01)
    over = rng.random((N, 3)) < 0.1
    run = rng.integers(0, 8, N)
    reward, terms = task.reward(task.reward_terms(*rargs), task.terminated(over, run, err, n_coll))
    for i in range(N):
        done = task.terminated(over[i], run[i], err[i], n_coll[i])
        row_reward, row_terms = task.reward(task.reward_terms(*(x[i] for x in rargs)), done)
        assert row_reward == reward[i] and all(row_terms[n] == terms[n][i] for n in terms)


def test_obstacle_centre_scale_is_the_feature_scale():
    feats = obstacle_features([OBSTACLE], 1)
    np.testing.assert_allclose(feats[0, 1:4] * OBSTACLE_CENTRE_SCALE_M, OBSTACLE.center_m)


def test_correction_scaling_inverts(rng):
    max_step, max_corr = 2e-4, 0.01
    now = rng.uniform(-max_corr, max_corr, (200, 3))
    target = np.clip(now + rng.uniform(-max_step, max_step, (200, 3)), -max_corr, max_corr)
    a = action_for_correction(target, now, max_step)
    assert np.all(np.abs(a) <= 1)
    np.testing.assert_allclose(next_correction(now, a, max_step, max_corr), target, 0, 1e-12)
    far = now + np.sign(rng.normal(size=(200, 3))) * 5 * max_step  # beyond one rate step
    a = action_for_correction(far, now, max_step)
    assert np.all(np.abs(a) == 1)  # the most the rate limit allows, towards the target


def test_env_action_for_correction_reaches_the_correction(tracking_env, rng):
    env = tracking_env
    env.reset(seed=3)
    step = env.max_correction_rate_m_s * env.dt
    for _ in range(20):
        now = env._correction_m.copy()
        target = np.clip(now + rng.uniform(-step, step, 3), -0.01, 0.01)
        _, _, term, _, info = env.step(env.action_for_correction(target))
        assert not term
        np.testing.assert_allclose(info["correction_m"], target, rtol=0, atol=1e-12)


def test_target_scaling_inverts(masts_env, rng):
    lim = masts_env.limits
    targets = rng.uniform(lim.low, lim.high, (100, 6))
    a = action_for_targets(targets, lim.low, lim.high)
    assert np.all(np.abs(a) <= 1 + 1e-12)
    np.testing.assert_allclose(targets_from_action(a, lim.low, lim.high), targets, 0, 1e-12)
    masts_env.reset(seed=0, options={"obstacles": [OBSTACLE]})
    for t in targets[:5]:
        _, _, _, _, info = masts_env.step(masts_env.action_for_targets(t))
        np.testing.assert_allclose(info["mast_target"], t, rtol=0, atol=1e-12)


@pytest.mark.parametrize("cls", [FeedbackController, CascadeController])
def test_baseline_actions_use_the_env_scaling(cls, tracking_env):
    """A controller built for the env (which calls ``env.action_for_correction``) acts as
    one built without it (the task module's inverse), and the pid's action is the rate
    formula ``clip((δ_target − δ_now) / (rate · dt), ±1)`` it used before."""
    env = tracking_env
    ctrl, free, twin = cls.for_env(env), cls.for_env(env), cls.for_env(env)
    free.env = None
    _, info = env.reset(seed=11)
    for c in (ctrl, free, twin):
        c.reset()
    max_step = env.max_correction_rate_m_s * env.dt
    for _ in range(30):
        a = ctrl.act(None, info)
        np.testing.assert_array_equal(a, free.act(None, info))
        if cls is FeedbackController:
            target = twin._pid_target(info)
            expected = np.clip((target - info["correction_m"]) / max_step, -1, 1)
            np.testing.assert_array_equal(a, expected.astype(np.float32))
        _, _, term, trunc, info = env.step(a)
        assert not (term or trunc)
