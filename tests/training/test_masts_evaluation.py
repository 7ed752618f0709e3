"""UCPR-Masts-v1 evaluation: the test (or validation) split one layout per episode, the masts
table and figures, the previous-action ablation kwarg, the planner's decision blocks and plan
cache."""

from __future__ import annotations

import csv

import gymnasium as gym
import numpy as np
import pytest

import ucpr_gym  # noqa: F401 - registers the ids
from agents import evaluate as ev
from agents import imitate as im
from tests.cli_checks import exit2 as _exit2
from ucpr_gym.baselines import MastPlannerPolicy, scripted_baselines
from ucpr_gym.errors import CliError
from ucpr_gym.figures.masts import episode_scene
from ucpr_gym.training.evaluate.masts import bank_episodes

ID = "UCPR-Masts-v1"


def test_bank_episodes_are_the_split_layouts_in_order_and_capped(capsys):
    env = gym.make(ID, split="test", difficulty="medium")
    pool = env.unwrapped.bank.indices((2,), "test")
    train = set(env.unwrapped.bank.indices((2,), "train"))
    eps = bank_episodes(env, 10**6)
    assert f"evaluating {len(pool)} episodes (one per layout)" in capsys.readouterr().out
    assert [e["bank_index"] for e in eps] == [int(j) for j in pool]  # capped at the split
    assert not train & {e["bank_index"] for e in eps}
    assert [e["bank_index"] for e in bank_episodes(env, 2)] == [int(j) for j in pool[:2]]
    env.close()
    v0 = gym.make("UCPR-Masts-v0")
    assert bank_episodes(v0, 3) is None
    v0.close()


def test_evaluate_v1_on_the_test_split_writes_the_masts_table_and_figures(tmp_path, capsys):
    out = tmp_path / "e"
    argv = ["--env", ID, "--baselines", "fixed_masts", "--episodes", "2", "--out", str(out)]
    assert ev.main(argv) == 0
    printed = capsys.readouterr().out
    assert "collision-free" in printed and "whole loops" in printed
    assert "compute per decision [ms]" in (out / "masts.md").read_text()
    with open(out / "episodes.csv") as fh:
        rows = list(csv.DictReader(fh))
    env = gym.make(ID, split="test")
    pool = env.unwrapped.bank.indices((1,), "test")
    assert [int(r["layout"]) for r in rows] == [int(j) for j in pool[:2]]
    assert [int(r["seed"]) for r in rows] == [10_000, 10_001]
    # fixed masts hit the layout (the bank's rule), so their episodes end early ...
    assert all(r["collision_free"] == "False" and r["whole_loop"] == "False" for r in rows)
    for name in ("masts_clearance.png", "masts_state.png", "masts_path_3d_fixed_masts.png"):
        assert (out / name).is_file()
    # ... and the figures' reference is the whole loop nonetheless
    scene = episode_scene(ID, {"split": "test"}, 10_000, {"bank_index": int(pool[0])})
    assert len(scene["p_ref_m"]) == env.unwrapped.episode_steps + 1
    assert int(rows[0]["steps"]) < env.unwrapped.decision_steps
    env.close()


def test_evaluate_v1_on_the_validation_split_replays_its_layouts(tmp_path, capsys):
    out = tmp_path / "e"
    argv = ["--env", ID, "--baselines", "fixed_masts", "--episodes", "2", "--out", str(out),
            "--split", "validation"]  # fmt: skip
    assert ev.main(argv) == 0
    capsys.readouterr()
    with open(out / "episodes.csv") as fh:
        layouts = [int(r["layout"]) for r in csv.DictReader(fh)]
    env = gym.make(ID, split="validation")
    bank = env.unwrapped.bank
    assert layouts == [int(j) for j in bank.indices((1,), "validation")[:2]]
    assert np.all(bank.split[layouts] == 2)
    assert "- split: `validation`" in (out / "results.md").read_text()
    env.close()


@pytest.mark.parametrize(
    ("argv", "match"),
    [
        (["--env", "UCPR-v0", "--split", "test"], "UCPR-v0 has no scenario bank"),
        (["--env", ID, "--split", "train", "--env-kwargs", "split=test"], "contradicts"),
        (["--env", ID, "--split", "val"], "invalid choice: 'val'"),
    ],
)
def test_evaluate_split_bad_input(tmp_path, capsys, argv, match):
    try:
        err = _exit2(ev.main, [*argv, "--out", str(tmp_path / "o")], capsys)
    except SystemExit as exc:  # argparse
        assert exc.code == 2
        err = capsys.readouterr().err
    assert match in err
    assert not (tmp_path / "o").exists()


def test_bank_episodes_replay_the_pool_the_env_draws_from_with_max_obstacles(capsys):
    """``max_obstacles=2`` draws from levels 1 and 2: evaluation replays that pool, not the
    level-1 layouts of the default difficulty."""
    from ucpr_gym.training.imitation.distil import layout_options

    env = gym.make(ID, split="test", max_obstacles=2)
    bank = env.unwrapped.bank
    pool = bank.indices((1, 2), "test")
    eps = bank_episodes(env, 10**6)
    assert [e["bank_index"] for e in eps] == [int(j) for j in pool]
    assert set(bank.level[[e["bank_index"] for e in eps]]) == {1, 2}
    assert f"has {len(pool)} layouts at max_obstacles=2;" in capsys.readouterr().out
    opts = layout_options(env, (0, len(pool) - 1), range(len(pool)))
    assert [o["bank_index"] for o in opts] == [int(j) for j in pool]  # imitation: the same
    with pytest.raises(CliError, match=f"{len(pool)} layouts at max_obstacles=2"):
        layout_options(env, (0, len(pool)), range(1))
    env.close()


@pytest.mark.parametrize(
    ("split", "said"),
    [
        ("test", "(the test split is for reporting (ucpr evaluate))"),
        ("validation", "(the validation split is for choosing among trained policies"),
        ("nosuch", "(splits: train, test, validation)"),
    ],
)
def test_imitate_refuses_a_split_other_than_train_naming_it(tmp_path, capsys, split, said):
    argv = ["--env", ID, "--env-kwargs", f"split={split}", "-f", str(tmp_path)]
    err = _exit2(im.main, argv, capsys)
    assert f"split={split!r}: imitation learns from the train layouts only {said}" in err, err
    assert not (tmp_path / "bc").exists()


def test_previous_action_kwarg_keeps_the_last_action_in_the_observation():
    plain = gym.make(ID).unwrapped
    env = gym.make(ID, previous_action=True).unwrapped
    assert env.observation_space.shape[0] == plain.observation_space.shape[0] + 6
    sl = env.observation_slices["prev_action"]
    env.reset(seed=3)
    action = np.array([0.3, -0.2, 0.1, 0.0, 0.5, -0.4], np.float32)
    obs, *_ = env.step(action)
    np.testing.assert_allclose(obs[sl], action, atol=1e-6)
    # every other entry is the plain observation's, on the same episode
    plain.reset(seed=3)
    other, *_ = plain.step(action)
    keep = np.ones(len(obs), bool)
    keep[sl] = False
    np.testing.assert_allclose(obs[keep], other, atol=1e-6)
    with pytest.raises(ValueError, match="previous_action must be True or False"):
        gym.make(ID, previous_action="yes")
    env.close()
    plain.close()


@pytest.mark.parametrize(
    "omit",
    [
        ["lookahead_3s", "target_clearance", "target_tension_margin"],  # no decision feature
        ["target_clearance"],  # the margin alone: computed without the clearance search
    ],
)
def test_omit_observation_leaves_groups_out_and_nothing_else_changes(omit):
    plain = gym.make(ID).unwrapped
    env = gym.make(ID, omit_observation=omit).unwrapped
    names = plain.observation_names
    assert env.observation_space.shape[0] == len(names) - 3 * len(omit)
    assert not set(env.observation_slices) & set(omit)
    keep = [names.index(n) for n in env.observation_names]
    obs, _ = env.reset(seed=3)
    other, _ = plain.reset(seed=3)
    np.testing.assert_array_equal(obs, other[keep])
    action = np.array([0.3, -0.2, 0.1, 0.0, 0.5, -0.4], np.float32)
    for _ in range(3):
        obs, r, *_, info = env.step(action)
        other, r_plain, *_, info_plain = plain.step(action)
        np.testing.assert_array_equal(obs, other[keep])
        assert r == r_plain and info["min_clearance_m"] == info_plain["min_clearance_m"]
    env.close()
    plain.close()


def test_omit_observation_bad_values():
    plain = gym.make(ID).unwrapped
    for bad, message in (
        (["clearence"], "'clearence' is not a group of the observation"),
        ("clearance", "must be a list of observation group names"),
        (5, "must be a list of observation group names"),
        (list(plain.observation_slices), "leaves no observation entry"),
    ):
        with pytest.raises(ValueError, match=message):
            gym.make(ID, omit_observation=bad)


class _Recorder:
    """A planner that records when it is asked and how often it is built."""

    built = 0

    def __init__(self, *args, **kwargs):
        type(self).built += 1
        self.asked = []

    def reset(self):
        pass

    def decide(self, k, masts_now):
        self.asked.append(k)
        return np.zeros(6)


@pytest.mark.parametrize(("decision_hz", "expected"), [(5, [0, 30, 50, 80]), (1, [0, 50, 100])])
def test_planner_decides_at_the_first_decision_of_every_half_second(decision_hz, expected):
    env = gym.make(ID, decision_hz=decision_hz)
    policy = MastPlannerPolicy(env, planner_cls=_Recorder)
    obs, info = env.reset(seed=0)
    policy.reset()
    steps = {5: 9, 1: 3}[decision_hz]  # 0 … 1.6 s at 5 Hz, 0 … 2 s at 1 Hz
    for _ in range(steps):
        obs, _, term, trunc, info = env.step(policy.act(obs, info))
    assert policy._planners[0].asked == expected
    env.close()


def test_plan_cache_reuses_the_plan_of_a_replayed_layout():
    env = gym.make(ID, split="test")  # bank layouts 0 and 1 are test layouts
    _Recorder.built = 0
    policy = MastPlannerPolicy(env, planner_cls=_Recorder, cache_plans=1)
    for index in (0, 0, 1, 0):
        env.reset(seed=index, options={"bank_index": index})
        policy.reset()
    assert _Recorder.built == 3  # layout 0, layout 1, layout 0 again (cache of one)
    uncached = MastPlannerPolicy(env, planner_cls=_Recorder)
    for _ in range(2):
        uncached.reset()
    assert _Recorder.built == 5
    assert [b.name for b in scripted_baselines(env)] == [
        "fixed_masts",
        "mast_planner",
        "mast_route",
    ]
    env.close()
