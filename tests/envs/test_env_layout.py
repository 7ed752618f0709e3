"""Named observation layouts: sizes, contents of every slice, and the docstring tables."""

from __future__ import annotations

import re

import numpy as np
import pytest

from ucpr_gym.envs.layout import ObservationLayout, lookahead_group
from ucpr_gym.envs.masts import task_v0 as masts_task
from ucpr_gym.envs.masts.v0 import UcprMastsEnv
from ucpr_gym.envs.tracking import task as tracking_task
from ucpr_gym.envs.tracking.env import UcprTrackingEnv
from ucpr_gym.geometry import Box

OBSTACLE = Box((0.3, 0.0, 0.2), (0.03, 0.03, 0.2))


@pytest.mark.parametrize(
    "kwargs",
    [
        {},
        {"lookahead_s": ()},
        {"lookahead_s": (0.1,)},
        {"lookahead_s": (0.1, 0.3, 0.5, 1.0)},
        {"lookahead_s": (0.2, 0.2)},
        {"action_mode": "cable"},
    ],
)
def test_tracking_names_match_the_observation_size(kwargs):
    env = UcprTrackingEnv(**kwargs)
    names = env.observation_names
    assert len(names) == env.observation_space.shape[0] == 20 + 3 * len(env.lookahead_s)
    assert len(set(names)) == len(names)
    slices = env.observation_slices
    covered = sorted(i for s in slices.values() for i in range(s.start, s.stop))
    assert covered == list(range(len(names)))  # the groups tile the observation
    axis = "x" if env.action_mode == "cartesian" else "1"
    assert names[slices["err"]] == ("err_x", "err_y", "err_z")
    assert names[slices["correction"]][0] == f"correction_{axis}"
    env.close()


@pytest.mark.parametrize(
    "kwargs",
    [{}, {"max_obstacles": 3}, {"lookahead_s": (0.5,)}, {"lookahead_s": (), "max_obstacles": 2}],
)
def test_masts_names_match_the_observation_size(kwargs):
    env = UcprMastsEnv(**kwargs)
    names = env.observation_names
    n = 32 + 3 * len(env.lookahead_s) + 10 * env.max_obstacles
    assert len(names) == env.observation_space.shape[0] == n
    assert len(set(names)) == len(names)
    for j in range(env.max_obstacles):
        assert names[env.observation_slices[f"obstacle_{j}"]][1] == f"obstacle_{j}_dx"
    env.close()


def test_tracking_slices_hold_their_quantities():
    """Every group, recomputed from ``info`` and the reference (delay 1 step)."""
    env = UcprTrackingEnv(lookahead_s=(0.1, 0.46))
    sl, dt = env.observation_slices, env.dt
    rng = np.random.default_rng(0)
    _, info = env.reset(seed=5)
    ref = env.reference
    prev_err = info["measured_error_m"]
    for step in range(12):
        a = rng.uniform(-1, 1, 3).astype(np.float32)
        obs, _, term, _, info = env.step(a)
        assert not term
        t = info["t_s"]
        err = info["measured_error_m"]  # p_meas − p_ref of the reading one step old
        p_meas = err + ref.sample(np.array([max(t - dt, 0.0)]))[0][0]
        np.testing.assert_allclose(obs[sl["err"]], err / 0.005, atol=1e-5)
        if step > 0:
            np.testing.assert_allclose(obs[sl["err_rate"]], (err - prev_err) / (dt * 0.05), 1e-4)
        for h in env.lookahead_s:
            ahead = ref.sample(np.array([t + round(h / dt) * dt]))[0][0]
            group = obs[sl[lookahead_group(h)]]
            np.testing.assert_allclose(group, (ahead - p_meas) / 0.05, atol=1e-5)
        ea = env.nominal.cable.stiffness_ea_n
        rest_ref = info["reference_cable_length_m"] / (1 + info["reference_tension_n"] / ea)
        expected = (info["winch_length_m"] - rest_ref) / 0.005
        np.testing.assert_allclose(obs[sl["winch_length"]], expected, atol=1e-5)
        np.testing.assert_array_equal(obs[sl["prev_action"]], a)
        np.testing.assert_allclose(obs[sl["correction"]], info["correction_m"] / 0.01, atol=1e-6)
        phase = 2 * np.pi * t / env.loop_duration_s
        np.testing.assert_allclose(obs[sl["phase"]], [np.sin(phase), np.cos(phase)], atol=1e-6)
        prev_err = err


def test_tracking_tension_slice_is_the_measured_tension():
    env = UcprTrackingEnv(sensor_delay_steps=0, randomization=False)
    weight = env.nominal.end_effector_mass_kg * env.nominal.gravity_m_s2
    env.reset(seed=1)
    for _ in range(5):
        obs, _, _, _, info = env.step(np.zeros(3, np.float32))
        tension = obs[env.observation_slices["tension"]] * weight
        assert np.all(np.abs(tension - info["tensions_n"]) < 5 * 0.2)  # 5 σ of the load cells


def test_masts_slices_hold_their_quantities():
    env = UcprMastsEnv(max_obstacles=2, lookahead_s=(0.5, 1.5))
    sl, dt, lim = env.observation_slices, env.dt, env.limits
    weight = env.nominal.end_effector_mass_kg * env.nominal.gravity_m_s2
    rng = np.random.default_rng(1)
    obs, info = env.reset(seed=2, options={"obstacles": [OBSTACLE]})
    prev_masts = info["mast_measured"]
    for _ in range(10):
        a = rng.uniform(-1, 1, 6).astype(np.float32)
        obs, _, term, _, info = env.step(a)
        assert not term
        k = info["k"]
        p_meas = obs[sl["p"]].astype(float) * 0.2
        np.testing.assert_allclose(p_meas - obs[sl["err"]] * 0.005, info["p_ref_m"], atol=1e-6)
        assert np.linalg.norm(p_meas - info["p_m"]) < 5 * 2e-4 * np.sqrt(3)  # motion capture σ
        for h in env.lookahead_s:
            ahead = env.reference.sample(np.array([min(k + round(h / dt), 1000) * dt]))[0][0]
            group = obs[sl[lookahead_group(h)]]
            np.testing.assert_allclose(group, (ahead - p_meas) / 0.1, atol=1e-5)
        masts = info["mast_measured"]
        np.testing.assert_allclose(obs[sl["mast"]], masts / lim.high, atol=1e-6)
        np.testing.assert_allclose(
            obs[sl["mast_rate"]], (masts - prev_masts) / dt / lim.rate, atol=1e-5
        )
        np.testing.assert_array_equal(obs[sl["prev_action"]], a)
        centre = (np.asarray(OBSTACLE.center_m) - p_meas) / 0.5
        np.testing.assert_allclose(obs[sl["obstacle_0"]][:4], [1.0, *centre], atol=1e-5)
        np.testing.assert_allclose(obs[sl["obstacle_0"]][4:7], np.array([0.03, 0.03, 0.2]) / 0.2)
        np.testing.assert_array_equal(obs[sl["obstacle_0"]][7:], [1.0, 1.0, 0.0])
        np.testing.assert_array_equal(obs[sl["obstacle_1"]], np.zeros(10))  # no 2nd obstacle
        clear = np.minimum(info["cable_clearance_m"] / 0.1, 10.0)
        np.testing.assert_allclose(obs[sl["clearance"]], clear, atol=1e-5)
        assert np.all(np.abs(obs[sl["tension"]] * weight - info["tensions_n"]) < 1.0)
        phase = 2 * np.pi * k / env.episode_steps
        np.testing.assert_allclose(obs[sl["phase"]], [np.sin(phase), np.cos(phase)], atol=1e-6)
        prev_masts = masts
    env.close()


def _table_groups(doc: str) -> list[str]:
    """The group column of the "## Observation Space" table of an env docstring."""
    section = doc.split("## Observation Space", 1)[1].split("\n    ## ", 1)[0]
    return re.findall(r"^\s*\|\s*``([^`]+)``\s*\|", section, flags=re.MULTILINE)


@pytest.mark.parametrize(
    ("cls", "kwargs"),
    [
        (UcprTrackingEnv, {}),
        (UcprTrackingEnv, {"lookahead_s": (0.1, 0.25, 2.0)}),
        (UcprMastsEnv, {}),
        (UcprMastsEnv, {"max_obstacles": 3}),
    ],
)
def test_docstring_table_lists_every_group_in_order(cls, kwargs):
    rows = _table_groups(cls.__doc__)
    assert len(rows) >= 8
    patterns = [
        re.compile(re.escape(r).replace("<h>", r"[0-9.e+-]+").replace("<j>", "[0-9]+"))
        for r in rows
    ]
    env = cls(**kwargs)
    groups = list(env.observation_slices)
    matched = [next(i for i, p in enumerate(patterns) if p.fullmatch(g)) for g in groups]
    assert matched == sorted(matched)  # the table's order is the observation's order
    assert set(matched) == set(range(len(rows)))  # no stale row
    env.close()


def test_layout_rejects_duplicate_groups():
    with pytest.raises(ValueError, match="appears twice"):
        ObservationLayout([("a", ("a_1",)), ("a", ("a_2",))])
    with pytest.raises(ValueError, match="not unique"):
        ObservationLayout([("a", ("x",)), ("b", ("x",))])


def test_task_layouts_are_the_env_layouts():
    env = UcprTrackingEnv(action_mode="cable", lookahead_s=(0.3,))
    assert env.observation_names == tracking_task.tracking_layout((0.3,), "cable").names
    env.close()
    assert masts_task.masts_layout((0.5,), 2).size == 32 + 3 + 20
