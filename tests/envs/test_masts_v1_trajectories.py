"""``UCPR-Masts-v1`` step by step against recorded trajectories: a faster step changes nothing.

Eight episodes (several seeds, every difficulty and split, decision rates 2, 2.5, 5 and 50 Hz,
random, fixed-mast, planner and route-planner actions; one ends on a collision, one on lasting
slack, one runs the whole loop, one collides without terminating) were recorded from the
per-control-step code (``tests/data/masts_v1_trajectories.npz``): every observation, reward,
terminated/truncated flag and every numeric ``info`` entry of every decision, and the reset's.
The layouts are stored with the trajectories (replayed through ``options["obstacles"]``), so a
regenerated scenario bank does not change them. Every count, flag and ending is compared
exactly; the floats bit for bit on the machine that recorded them, and to 1e-8 (relative and
absolute) on any other, whose CPU or library builds may round reductions differently
(measured: the file against a machine with an AMD EPYC, numpy 2.4.6, every discrete entry
equal and no float more than 3.1e-9 apart; the cause — SIMD dispatch or a library version —
was not isolated).

Re-record on purpose only, when a behaviour change is intended:
``python tests/envs/test_masts_v1_trajectories.py --write``.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

import ucpr_gym  # noqa: F401 - registers the ids
from ucpr_gym.baselines.masts import MastPlannerPolicy
from ucpr_gym.masts.route import MastRoutePlanner
from ucpr_gym.masts.scenarios import obstacle_to_config

DATA = Path(__file__).parents[1] / "data" / "masts_v1_trajectories.npz"
#: Float tolerance against the recorded file (another machine's rounding; module docstring).
FLOAT_RTOL = 1e-8

#: (name, env kwargs, seed, layout (level, split, position in the bank's pool), policy,
#: at most this many decisions, how the episode must end when recorded)
EPISODES: tuple[tuple[str, dict[str, Any], int, tuple[int, str, int], str, int, str], ...] = (
    ("slack", {}, 0, (1, "train", 0), "random", 40, "slack"),
    ("collision", {}, 2, (1, "train", 1), "fixed", 40, "collision"),
    ("route_medium", {"difficulty": "medium"}, 4, (2, "train", 2), "route", 40, "loop"),
    (
        "route_hard_test",
        {"difficulty": "hard", "split": "test"},
        5,
        (3, "test", 0),
        "route",
        40,
        "any",
    ),
    (
        "planner_5hz_prev",
        {"decision_hz": 5, "previous_action": True},
        6,
        (1, "test", 3),
        "planner",
        20,
        "any",
    ),
    (
        "random_50hz_ideal",
        {"decision_hz": 50, "randomization": False},
        7,
        (1, "train", 4),
        "random",
        60,
        "any",
    ),
    (
        "fixed_no_terminate",
        {"terminate_on_collision": False, "difficulty": "mixed"},
        8,
        (3, "train", 5),
        "fixed",
        40,
        "collides",
    ),
    (
        "random_2p5hz",
        {"decision_hz": 2.5, "difficulty": "medium"},
        9,
        (2, "test", 6),
        "random",
        40,
        "any",
    ),
)


def _flat(d: dict[str, Any], prefix: str, out: dict[str, np.ndarray]) -> None:
    """Every numeric entry of ``d`` (nested dicts too) as arrays under ``prefix/key``."""
    for key, value in d.items():
        if isinstance(value, dict):
            _flat(value, f"{prefix}/{key}", out)
        elif key != "obstacles":
            out[f"{prefix}/{key}"] = np.asarray(value)


def _layouts() -> dict[str, str]:
    from ucpr_gym.masts.scenario_bank import ScenarioBank

    bank = ScenarioBank.load()
    out = {}
    for name, _, _, (level, split, j), *_ in EPISODES:
        index = int(bank.indices((level,), split)[j])
        out[name] = json.dumps([obstacle_to_config(o) for o in bank.layout(index)])
    return out


def _policy(kind: str, env: gym.Env, seed: int):
    if kind == "route":
        return MastPlannerPolicy(env, planner_cls=MastRoutePlanner)
    if kind == "planner":
        return MastPlannerPolicy(env)
    rng = np.random.default_rng(1000 + seed)

    class _Open:
        def reset(self) -> None:
            pass

        def act(self, obs, info):
            if kind == "fixed":
                return np.zeros(6, dtype=np.float32)
            return rng.uniform(-1.0, 1.0, 6).astype(np.float32)

    return _Open()


def rollout(index: int, layout_json: str) -> dict[str, np.ndarray]:
    """The recorded quantities of episode ``index`` from the current code."""
    name, kwargs, seed, _, kind, n_max, _ = EPISODES[index]
    env = gym.make("UCPR-Masts-v1", **kwargs)
    obs, info = env.reset(seed=seed, options={"obstacles": json.loads(layout_json)})
    policy = _policy(kind, env, seed)
    policy.reset()
    out: dict[str, np.ndarray] = {}
    _flat(info, "reset", out)
    obs_list, rewards, ends, steps = [obs], [], [], []
    for _ in range(n_max):
        obs, reward, terminated, truncated, info = env.step(policy.act(obs, info))
        obs_list.append(obs)
        rewards.append(reward)
        ends.append((terminated, truncated))
        flat: dict[str, np.ndarray] = {}
        _flat(info, "info", flat)
        steps.append(flat)
        if terminated or truncated:
            break
    env.close()
    out["obs"] = np.array(obs_list)
    out["reward"] = np.array(rewards)
    out["ends"] = np.array(ends)
    for key in steps[0]:  # entries of every decision
        out[key] = np.array([s[key] for s in steps])
    for key in set(steps[-1]) - set(steps[0]):  # entries of the last decision only
        out[f"last/{key}"] = steps[-1][key]
    return {f"{name}/{k}": v for k, v in out.items()}


def _ending(data: dict[str, np.ndarray], name: str) -> str:
    terminated, truncated = data[f"{name}/ends"][-1]
    if truncated:
        return "loop"
    if terminated and data[f"{name}/info/n_collisions"][-1] > 0:
        return "collision"
    if terminated and data[f"{name}/info/decision_slack_steps"][-1] >= 5:
        return "slack"
    return "other"


@pytest.fixture(scope="module")
def recorded():
    with np.load(DATA) as f:
        return {k: f[k] for k in f.files}


def test_recorded_episodes_cover_the_endings(recorded):
    """The file really holds a collision, a lasting slack, a whole loop and collisions that
    do not end the episode (so that the comparison below exercises them)."""
    assert _ending(recorded, "collision") == "collision"
    assert _ending(recorded, "slack") == "slack"
    assert _ending(recorded, "route_medium") == "loop"
    assert recorded["route_medium/last/info/is_success"]
    coll = recorded["fixed_no_terminate/info/n_collisions"]
    assert coll.sum() > 0 and not recorded["fixed_no_terminate/ends"][:-1].any()
    assert len(recorded["random_50hz_ideal/reward"]) == 60  # one control step per decision


@pytest.mark.parametrize("index", range(len(EPISODES)), ids=[e[0] for e in EPISODES])
def test_step_reproduces_the_recorded_trajectory(recorded, index):
    name = EPISODES[index][0]
    got = rollout(index, str(recorded[f"{name}/layout"]))
    want = {k: v for k, v in recorded.items() if k.startswith(f"{name}/") and k != f"{name}/layout"}
    assert sorted(got) == sorted(want)
    for key, value in want.items():
        if value.dtype.kind == "f":
            assert got[key].shape == value.shape, key
            np.testing.assert_allclose(
                got[key], value, rtol=FLOAT_RTOL, atol=FLOAT_RTOL, err_msg=key
            )
        else:
            np.testing.assert_array_equal(got[key], value, err_msg=key)


if __name__ == "__main__":
    if sys.argv[1:] != ["--write"]:
        sys.exit("usage: python tests/envs/test_masts_v1_trajectories.py --write")
    layouts = _layouts()
    data: dict[str, np.ndarray] = {}
    for i, episode in enumerate(EPISODES):
        name, want = episode[0], episode[-1]
        data.update(rollout(i, layouts[name]))
        data[f"{name}/layout"] = np.array(layouts[name])
        end = _ending(data, name)
        print(f"{name}: {len(data[f'{name}/reward'])} decisions, ends: {end}")
        if want not in ("any", "collides") and end != want:
            sys.exit(f"{name} was meant to end on {want}, ended on {end}: choose another seed")
    np.savez_compressed(DATA, **data)
    print(f"wrote {DATA} ({DATA.stat().st_size / 1e3:.0f} kB, {len(data)} arrays)")
