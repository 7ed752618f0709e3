"""Constructor and reset arguments a robot cannot run, or that cannot fit in memory, are
refused with one-line ValueErrors, by the single envs and by their batched backends alike."""

from __future__ import annotations

import re

import gymnasium as gym
import numpy as np
import pytest

import ucpr_gym  # noqa: F401 - registers the ids
from ucpr_gym.envs.arguments import MAX_EPISODE_STEPS
from ucpr_gym.params import default_robot
from ucpr_gym.planning.paths.reference import METHODS, Reference
from ucpr_gym.planning.paths.segments import paper_path
from ucpr_gym.planning.timing.feasibility import PlanInfeasibleError, check_feasibility


def _refusal(env_id: str, vector: bool = False, **kwargs) -> str:
    with pytest.raises(ValueError) as err:
        if vector:
            gym.make_vec(env_id, num_envs=2, **kwargs)
        else:
            gym.make(env_id, **kwargs)
    message = str(err.value)
    assert "\n" not in message and len(message) < 400
    return message


def _speed_that_fits(message: str) -> float:
    return float(re.search(r"speed=([0-9.e+-]+) or less fits", message).group(1))


@pytest.mark.parametrize("planner", ["quintic", "cycloid", "double_s"])
def test_speed_the_nominal_robot_cannot_follow_is_refused_with_the_speed_that_fits(planner):
    message = _refusal("UCPR-v0", planner=planner, speed=32.0, randomization=False)
    assert "speed=32" in message and planner in message
    fits = _speed_that_fits(message)
    robot = default_robot()
    # The env refuses exactly what `ucpr plan`'s check refuses: the speed named fits, 1% more not.
    check_feasibility(Reference(paper_path(), planner, fits), robot)
    with pytest.raises(PlanInfeasibleError):
        check_feasibility(Reference(paper_path(), planner, fits * 1.01), robot)
    gym.make("UCPR-v0", planner=planner, speed=fits).close()
    assert _refusal("UCPR-v0", planner=planner, speed=fits * 1.01).startswith("speed=")


def test_masts_env_refuses_an_infeasible_speed():
    message = _refusal("UCPR-Masts-v0", speed=40.0)
    gym.make("UCPR-Masts-v0", speed=_speed_that_fits(message)).close()


@pytest.mark.parametrize("planner", [*METHODS, "random"])
def test_every_default_planner_passes_the_check_with_randomisation(planner):
    env = gym.make("UCPR-v0", planner=planner)
    for seed in range(3):
        env.reset(seed=seed)
    env.close()


def test_random_paths_pass_the_check_over_many_seeds():
    env = gym.make("UCPR-v0", path="random", planner="random")
    for seed in range(30):
        _, info = env.reset(seed=seed)
        assert info["path"] == "random"
    env.close()


def test_reference_is_checked_once_per_distinct_reference(monkeypatch):
    import ucpr_gym.envs.tracking.references as tracking

    env = gym.make("UCPR-v0", planner="random").unwrapped
    calls = []
    monkeypatch.setattr(tracking, "check_reference", lambda *a, **k: calls.append(a))
    for seed in range(8):
        env.reset(seed=seed)
    assert calls == []  # the fixed path's four references were checked at make
    env.close()


@pytest.mark.parametrize(
    ("env_id", "kwargs", "named"),
    [
        ("UCPR-v0", {"speed": 1e-9}, "speed=1e-09"),
        ("UCPR-v0", {"n_loops": 10**6 // 500 + 1}, "n_loops=2001"),
        ("UCPR-v0", {"n_loops": 10**9}, "n_loops must be an int <= 1_000_000"),
        ("UCPR-v0", {"n_loops": 10**400}, "n_loops must be an int <= 1_000_000"),
        ("UCPR-v0", {"speed": 1e-300}, "speed=1e-300"),
        ("UCPR-Masts-v0", {"speed": 1e-9}, "speed=1e-09"),
    ],
)
def test_episode_length_is_bounded_naming_the_arguments(env_id, kwargs, named):
    message = _refusal(env_id, **kwargs)
    assert named in message and f"{MAX_EPISODE_STEPS:_}" in message


def test_the_bound_says_which_speed_fits():
    fits = float(re.search(r"speed >= ([0-9.e+-]+)", _refusal("UCPR-v0", speed=1e-3)).group(1))
    env = gym.make("UCPR-v0", speed=fits)
    assert env.unwrapped.episode_steps <= MAX_EPISODE_STEPS
    env.close()


@pytest.mark.parametrize("env_id", ["UCPR-v0", "UCPR-Masts-v0"])
@pytest.mark.parametrize("bad", [float("nan"), float("inf"), -float("inf"), "1", None, True])
def test_reward_weights_must_be_finite_numbers(env_id, bad):
    message = _refusal(env_id, reward_weights={"tracking": bad})
    assert "reward weight 'tracking'" in message


@pytest.mark.parametrize("env_id", ["UCPR-v0", "UCPR-Masts-v0"])
def test_reward_weights_must_be_a_mapping(env_id):
    assert "reward_weights" in _refusal(env_id, reward_weights=[("tracking", 1.0)])


@pytest.mark.parametrize(
    ("env_id", "kwargs"),
    [
        ("UCPR-v0", {"speed": 32.0}),
        ("UCPR-v0", {"speed": 1e-9}),
        ("UCPR-v0", {"n_loops": 10**9}),
        ("UCPR-v0", {"reward_weights": {"slack": float("nan")}}),
        ("UCPR-v0", {"planner": "topp", "path": "random"}),
        ("UCPR-Masts-v0", {"speed": 40.0}),
        ("UCPR-Masts-v0", {"speed": 1e-9}),
        ("UCPR-Masts-v0", {"reward_weights": {"tracking": float("inf")}}),
        ("UCPR-Masts-v1", {"speed": 40.0}),
        ("UCPR-Masts-v1", {"decision_hz": 7}),
        ("UCPR-Masts-v1", {"difficulty": "hard", "max_obstacles": 2}),
        ("UCPR-Masts-v1", {"reward_weights": {"tracking": float("inf")}}),
    ],
)
def test_batched_backend_gives_the_same_errors(env_id, kwargs):
    assert _refusal(env_id, vector=True, **kwargs) == _refusal(env_id, **kwargs)


def test_time_optimal_reference_episode_at_half_speed():
    env = gym.make("UCPR-v0", planner="topp", speed=0.5, randomization=False)
    ref = Reference(paper_path(), "topp", 0.5, robot=default_robot())
    assert env.unwrapped.loop_duration_s == ref.duration_s
    assert env.spec.max_episode_steps == round(ref.duration_s * 50)
    obs, info = env.reset(seed=0)
    assert info["planner"] == "topp"
    for _ in range(20):
        obs, reward, terminated, truncated, info = env.step(np.zeros(3, np.float32))
        assert np.all(np.isfinite(obs)) and np.isfinite(reward) and not terminated
    np.testing.assert_allclose(info["p_ref_m"], ref.sample(20 * 0.02)[0][0], atol=1e-12)
    env.close()


def test_time_optimal_reference_at_full_speed_passes_the_check_and_faster_does_not():
    gym.make("UCPR-v0", planner="topp", speed=1.0).close()
    assert "planner 'topp'" in _refusal("UCPR-v0", planner="topp", speed=1.2)


def test_time_optimal_reference_in_the_batched_backend_equals_the_single_env():
    kwargs = {"planner": "topp", "speed": 0.5, "randomization": False}
    single = gym.make("UCPR-v0", **kwargs)
    vec = gym.make_vec("UCPR-v0", num_envs=2, **kwargs)
    obs, _ = single.reset(seed=3)
    vobs, _ = vec.reset(seed=[3, 4])
    np.testing.assert_allclose(vobs[0], obs, atol=1e-6)
    single.close()
    vec.close()


def test_random_planner_never_draws_the_time_optimal_reference():
    env = gym.make("UCPR-v0", planner="random")
    planners = {env.reset(seed=seed)[1]["planner"] for seed in range(20)}
    assert planners <= set(METHODS) and len(planners) > 1
    env.close()


def test_reset_option_with_a_reference_the_robot_cannot_run_is_refused():
    env = gym.make("UCPR-v0", speed=31.0, randomization=False)  # quintic fits up to 31.93
    with pytest.raises(ValueError, match=r"planner 'cycloid'.*speed=30\.\d+ or less fits"):
        env.reset(seed=0, options={"planner": "cycloid"})  # cycloid fits up to 30.2
    _, info = env.reset(seed=0)
    assert info["planner"] == "quintic"
    env.close()
