"""UCPR-Masts-v1's observation: no previous action; the decision features against theory."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import ucpr_gym  # noqa: F401 - registers the ids
from ucpr_gym.envs.masts.task_v0 import CLEARANCE_SCALE_M
from ucpr_gym.geometry import Box, Cylinder, segment_distances
from ucpr_gym.model.kinematics import anchor_points, attachment_offsets, cable_vectors, make_q

LAYOUT = [
    Box((0.25, 0.1, 0.15), (0.03, 0.04, 0.15), 0.4),
    Cylinder((-0.2, -0.15, 0.12), 0.035, 0.24),
]


@pytest.fixture(scope="module")
def env():
    e = gym.make("UCPR-Masts-v1").unwrapped
    yield e
    e.close()


def test_layout_has_no_previous_action_and_names_every_entry(env):
    sl = env.observation_slices
    assert "prev_action" not in sl and len(env.observation_names) == env.observation_space.shape[0]
    assert {"target_clearance", "target_tension_margin", "clearance", "obstacle_2"} <= set(sl)


def test_decision_features_against_independent_geometry_and_statics(env):
    obs, _ = env.reset(seed=3, options={"obstacles": LAYOUT})
    targets = np.array([0.1, -0.2, 0.3, 0.05, -0.1, 0.15])
    idx = np.minimum(env._k + env._horizon, env.episode_steps)
    p, a = env._ff.p_m[idx], env._acc[idx]
    clear, margin = env.task.decision_features(env.nominal, env.obstacles, p, a, targets)
    # clearance: the grid-refined segment distances of ucpr_gym.geometry
    q = make_q(
        p, np.broadcast_to(targets[:3], (len(p), 3)), np.broadcast_to(targets[3:], (len(p), 3))
    )
    pul = anchor_points(env.nominal, q)  # (n, 3, 3)
    b = p[:, None, :] + attachment_offsets(env.nominal)
    ref = segment_distances(b.reshape(-1, 3), pul.reshape(-1, 3), LAYOUT).reshape(len(p), 3, -1)
    np.testing.assert_allclose(clear, ref.min(axis=(0, 2)), atol=5e-4)
    # tension: m_e (a + g e_z) = Σ T_i u_i solved per sample with numpy's solver
    robot = env.nominal
    u = cable_vectors(robot, q)
    u = u / np.linalg.norm(u, axis=-1, keepdims=True)  # (n, 3 cables, 3)
    rhs = robot.end_effector_mass_kg * (a + np.array([0, 0, robot.gravity_m_s2]))
    t = np.linalg.solve(np.swapaxes(u, -1, -2), rhs[..., None])[..., 0]
    np.testing.assert_allclose(margin, t.min(0) - robot.cable.tension_min_n, rtol=1e-9)


def test_capped_decision_clearance_gives_the_observation_of_the_uncapped_one(env):
    """The observation computes the clearance capped at OBS_CLEARANCE_CAP_M: below the cap
    the very same values, above it a value the observation clips to the same OBS_CLIP."""
    from ucpr_gym.envs.masts.task_v0 import OBS_CLIP
    from ucpr_gym.envs.masts.task_v1 import OBS_CLEARANCE_CAP_M

    env.reset(seed=3, options={"obstacles": LAYOUT})
    idx = np.minimum(env._k + env._horizon, env.episode_steps)
    p, a = env._ff.p_m[idx], env._acc[idx]
    rng = np.random.default_rng(0)
    far = [Cylinder((0.0, 0.0, -5.0), 0.03, 0.1)]  # every cable ≥ 1 m away: capped
    for obstacles in (list(LAYOUT), far, [*LAYOUT, *far]):
        for targets in (np.zeros(6), rng.uniform(-0.3, 0.3, 6)):
            full, m_full = env.task.decision_features(env.nominal, obstacles, p, a, targets)
            cap, m_cap = env.task.decision_features(
                env.nominal, obstacles, p, a, targets, OBS_CLEARANCE_CAP_M
            )
            np.testing.assert_array_equal(cap, np.minimum(full, OBS_CLEARANCE_CAP_M))
            if obstacles is far:  # the capped case is exercised
                assert np.all(full > OBS_CLEARANCE_CAP_M)
            else:  # and the near one
                assert np.all(full < OBS_CLEARANCE_CAP_M)
            np.testing.assert_array_equal(m_cap, m_full)
            np.testing.assert_array_equal(
                np.minimum(cap / CLEARANCE_SCALE_M, OBS_CLIP),
                np.minimum(full / CLEARANCE_SCALE_M, OBS_CLIP),
            )


def test_reset_observation_uses_the_nominal_targets(env):
    obs, _ = env.reset(seed=3, options={"obstacles": LAYOUT})
    idx = np.minimum(env._horizon, env.episode_steps)
    clear, _ = env.task.decision_features(
        env.nominal, env.obstacles, env._ff.p_m[idx], env._acc[idx], np.zeros(6)
    )
    got = obs[env.observation_slices["target_clearance"]]
    np.testing.assert_allclose(got, np.minimum(clear / CLEARANCE_SCALE_M, 10.0), rtol=1e-6)


def test_bank_resets_never_build_the_generators_aim_table():
    """A v1 env draws its layouts from the bank: the generator's aim table (the costly part
    of building it) is made only when a fresh layout is drawn, and then as before."""
    e = gym.make("UCPR-Masts-v1").unwrapped
    try:
        e.reset(seed=0)
        e.step(np.zeros(6, dtype=np.float32))
        assert "_aims" not in vars(e.generator)
        assert len(e.generator.sample(np.random.default_rng(5)).obstacles) == 1
        for lazy, eager in zip(vars(e.generator)["_aims"], e.generator._targets(), strict=True):
            np.testing.assert_array_equal(lazy, eager)
    finally:
        e.close()


def _run_to_the_end(env, seed: int, index: int) -> tuple[int, dict]:
    env.reset(seed=seed, options={"bank_index": index})
    zero, done, n = np.zeros(6, dtype=np.float32), False, 0
    while not done:
        _, _, term, trunc, info = env.step(zero)
        done, n = term or trunc, n + info["control_steps"]
    return n, info


def test_an_episode_ending_within_a_decision_draws_only_the_readings_it_made():
    """A decision draws its sensor noise at once; when the episode ends before the
    decision's last control step, the Generator is left where the readings one by one
    leave it (a reset without a seed then continues the same stream)."""
    fast = gym.make("UCPR-Masts-v1", decision_hz=50).unwrapped
    slow = gym.make("UCPR-Masts-v1").unwrapped
    try:
        index = int(slow.layout_pool[1])
        n_fast, info_fast = _run_to_the_end(fast, 2, index)
        n_slow, info_slow = _run_to_the_end(slow, 2, index)
        assert n_fast == n_slow and n_slow % slow.steps_per_decision != 0  # ended within one
        assert info_slow["n_collisions"] > 0 and info_fast["n_collisions"] > 0
        assert fast.np_random.bit_generator.state == slow.np_random.bit_generator.state
        np.testing.assert_array_equal(fast.reset()[1]["obstacles"], slow.reset()[1]["obstacles"])
    finally:
        fast.close()
        slow.close()


@pytest.mark.parametrize("collide_ends", [True, False])
def test_plain_python_termination_equals_the_task_law(env, collide_ends):
    from ucpr_gym.sim.state import StepEvents

    e = gym.make("UCPR-Masts-v1", terminate_on_collision=collide_ends).unwrapped
    try:
        rng = np.random.default_rng(1)
        for _ in range(300):
            over = rng.random(3) < 0.1
            ev = StepEvents(over, over, np.zeros(3), np.zeros(3))
            e._slack_run = int(rng.integers(0, e.max_slack_steps + 2))
            e._n_coll = int(rng.integers(0, 3) * (rng.random() < 0.3))
            err = float(rng.uniform(0.0, 2 * e.max_error_m))
            law = e.task.terminated(over, e._slack_run, err, e._n_coll)
            assert e._failure(ev, err) is bool(law)
    finally:
        e.close()
