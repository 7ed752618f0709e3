"""The scenario bank of UCPR-Masts-v1: format, splits, verification, errors and the env's use."""

from __future__ import annotations

import hashlib
import json
import time

import gymnasium as gym
import numpy as np
import pytest

import ucpr_gym  # noqa: F401 - registers the ids
from ucpr_gym.geometry import Box, Cylinder, Sphere
from ucpr_gym.masts.scenario_bank import (
    DEFAULT_BANK_PATH,
    SPLIT_SEEDS,
    ScenarioBank,
    decode_obstacles,
    encode_obstacles,
    make_generator,
    quantised,
    save_bank,
)


@pytest.fixture(scope="module")
def bank():
    return ScenarioBank.load()


def test_encode_decode_round_trip_is_exact_after_quantisation():
    obs = [Box((0.1, 0.2, 0.15), (0.03, 0.045, 0.15), 0.3), Cylinder((-0.1, 0.05, 0.2), 0.04, 0.4)]
    q = quantised(obs)
    assert decode_obstacles(encode_obstacles(q, 3)) == q
    assert all(abs(a.center_m[0] - b.center_m[0]) < 1e-7 for a, b in zip(q, obs, strict=True))
    assert decode_obstacles(encode_obstacles([Sphere((0, 0, 0.1), 0.05)]))[0].radius_m == (
        pytest.approx(0.05)
    )


def test_packaged_bank_has_disjoint_splits_and_every_level(bank):
    counts = bank.counts()
    for n in (1, 2, 3):  # at least 2,000 train and 200 test and validation layouts per level
        assert counts["train"][n] >= 2000 and counts["test"][n] >= 200, counts
        assert counts["validation"][n] >= 200, counts
    seeds = [
        set(zip(bank.level[bank.split == j], bank.seed[bank.split == j], strict=True))
        for j in range(3)
    ]
    # the layouts themselves (obstacle rows), not only their seeds, are disjoint
    contents = [{row.tobytes() for row in bank.obstacles[bank.split == j]} for j in range(3)]
    for a, b in ((0, 1), (0, 2), (1, 2)):
        assert not seeds[a] & seeds[b] and not contents[a] & contents[b], (a, b)
    assert bank.seed[bank.split == 0].max() < SPLIT_SEEDS["test"]
    assert SPLIT_SEEDS["test"] <= bank.seed[bank.split == 1].min()
    assert bank.seed[bank.split == 1].max() < SPLIT_SEEDS["validation"]
    assert SPLIT_SEEDS["validation"] <= bank.seed[bank.split == 2].min()
    for j in range(len(bank.level)):
        assert len(bank.layout(j)) == bank.level[j]
    assert bank.meta["reference"]["speed"] == 4.0 and "stats" in bank.meta


#: The version-1 bank (train and test only): its rows and their sha256 over level, split,
#: seed, obstacles, margins and plan. The validation split was appended after them.
V1_ROWS, V1_DIGEST = 6600, "dc8ad26f80409fd8b8e3d17b02e6deacd306ba96e6e0a5f8af1d29f060c25704"


def test_train_and_test_rows_are_the_version_1_banks_and_validation_follows(bank):
    """Adding the validation split changed no train or test layout, index or level."""
    rows = slice(0, V1_ROWS)
    digest = hashlib.sha256()
    for a in (bank.level, bank.split, bank.seed, bank.obstacles, bank.margins):
        digest.update(np.ascontiguousarray(a[rows]).tobytes())
    digest.update(np.ascontiguousarray(bank.plan[rows, :41]).tobytes())
    assert digest.hexdigest() == V1_DIGEST
    assert not bank.plan[rows, 41:].any()
    assert np.all(bank.split[V1_ROWS:] == 2) and np.all(bank.split[:V1_ROWS] != 2)
    assert bank.meta["version"] == 2


def test_a_version_1_bank_still_loads_and_an_unknown_version_is_refused(tmp_path, bank):
    j = int(np.flatnonzero(bank.split == 0)[0])
    row = {k: getattr(bank, k)[j] for k in ("level", "split", "seed", "obstacles", "margins")}
    for version in (1, 2):
        save_bank(tmp_path / "b.npz", [{**row, "plan": bank.plan[j]}], {"version": version})
        assert ScenarioBank.load(tmp_path / "b.npz").counts()["train"][int(row["level"])] == 1
    save_bank(tmp_path / "b.npz", [{**row, "plan": bank.plan[j]}], {"version": 3})
    with pytest.raises(ValueError, match=r"of version 3 \(expected 1 or 2\)"):
        ScenarioBank.load(tmp_path / "b.npz")


def test_stored_margins_match_a_fresh_verification(bank):
    """Re-verifying a stored layout with the bank's generator gives the stored margins: the
    fixed masts hit it, the planner clears it by the acceptance margin."""
    gen = make_generator()
    j = int(np.flatnonzero(bank.level == 1)[0])
    nominal, planned, tension = gen.verify(bank.layout(j))
    assert np.allclose(bank.margins[j], [nominal, planned, tension], rtol=1e-6, atol=1e-6)
    assert nominal <= 0.0 and planned >= gen.accept_clearance_m
    assert tension >= gen.robot.cable.tension_min_n + gen.tension_margin_n


def test_missing_and_corrupt_bank_files_name_the_file_and_the_command(tmp_path):
    missing = tmp_path / "none.npz"
    with pytest.raises(ValueError, match=r"none\.npz does not exist.*make_scenario_bank"):
        ScenarioBank.load(missing)
    bad = tmp_path / "bad.npz"
    bad.write_bytes(b"not a zip file")
    with pytest.raises(ValueError, match=r"bad\.npz is corrupt.*make_scenario_bank"):
        ScenarioBank.load(bad)
    old = tmp_path / "old.npz"
    save_bank(old, [], {"version": 0})
    with pytest.raises(ValueError, match="version 0"):
        ScenarioBank.load(old)
    with pytest.raises(ValueError, match="does not exist"):
        gym.make("UCPR-Masts-v1", bank=str(missing))


def test_a_bank_without_an_array_or_with_non_finite_obstacles_is_corrupt(tmp_path, bank):
    arrays = {k: v for k, v in np.load(DEFAULT_BANK_PATH).items()}
    partial = tmp_path / "partial.npz"
    np.savez_compressed(partial, **{k: v for k, v in arrays.items() if k != "plan"})
    with pytest.raises(ValueError, match=r"partial\.npz is corrupt.*plan.*make_scenario_bank"):
        ScenarioBank.load(partial)
    arrays["obstacles"] = arrays["obstacles"].copy()
    arrays["obstacles"][0, 0, 1] = np.nan
    nan = tmp_path / "nan.npz"
    np.savez_compressed(nan, **arrays)
    with pytest.raises(ValueError, match=r"nan\.npz is corrupt.*make_scenario_bank"):
        ScenarioBank.load(nan)


def test_max_obstacles_draws_the_levels_up_to_it(bank):
    env = gym.make("UCPR-Masts-v1", max_obstacles=2).unwrapped
    assert set(bank.level[env.layout_pool]) == {1, 2}
    assert np.all(bank.split[env.layout_pool] == 0)
    env.close()


def test_save_bank_round_trip(tmp_path, bank):
    rows = [
        {
            "level": int(bank.level[0]),
            "split": int(bank.split[0]),
            "seed": int(bank.seed[0]),
            "obstacles": bank.obstacles[0],
            "margins": bank.margins[0],
            "plan": bank.plan[0],
        }
    ]
    path = tmp_path / "one.npz"
    save_bank(path, rows, {**bank.meta})
    again = ScenarioBank.load(path)
    assert np.array_equal(again.obstacles[0], bank.obstacles[0])
    assert json.dumps(again.meta, sort_keys=True) == json.dumps(bank.meta, sort_keys=True)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"split": "valid"}, r"split must be one of \['test', 'train', 'validation'\], got 'vali"),
        ({"difficulty": "extreme"}, "difficulty must be one of"),
        ({"decision_hz": 3}, "decision_hz must divide"),
        ({"decision_hz": 0}, "decision_hz must"),
        ({"decision_hz": 100}, "decision_hz must divide"),
        ({"speed": 8.0}, "was made for the reference"),
        ({"max_obstacles": 4}, r"max_obstacles must be one of the bank's levels \[1, 2, 3\]"),
        ({"max_obstacles": 0}, "max_obstacles must be one of"),
        ({"max_obstacles": True}, "max_obstacles must be one of"),
        ({"max_obstacles": 2, "difficulty": "hard"}, "not both"),
    ],
)
def test_bad_arguments(kwargs, match):
    with pytest.raises(ValueError, match=match):
        gym.make("UCPR-Masts-v1", **kwargs)


def test_splits_and_levels_draw_from_their_own_layouts(bank):
    env = gym.make("UCPR-Masts-v1", split="test", difficulty="medium").unwrapped
    for seed in range(4):
        _, info = env.reset(seed=seed)
        j = info["bank_index"]
        assert bank.split[j] == 1 and bank.level[j] == 2 and len(info["obstacles"]) == 2
    env.close()
    env = gym.make("UCPR-Masts-v1").unwrapped
    _, info = env.reset(seed=0)
    assert bank.split[info["bank_index"]] == 0 and bank.level[info["bank_index"]] == 1
    env.close()
    env = gym.make("UCPR-Masts-v1", split="validation", difficulty="hard").unwrapped
    assert set(bank.split[env.layout_pool]) == {2} and set(bank.level[env.layout_pool]) == {3}
    for seed in range(4):
        _, info = env.reset(seed=seed)
        assert bank.split[info["bank_index"]] == 2 and len(info["obstacles"]) == 3
    env.close()


def test_bad_reset_options_change_nothing():
    env = gym.make("UCPR-Masts-v1").unwrapped
    env.reset(seed=0)
    before = env.obstacles
    for options in (
        {"obstacles": [{"type": "box", "center_m": [0.1, 0.0, 0.1]}]},
        {
            "obstacles": [
                {
                    "type": "cylinder",
                    "center_m": [0.1, 0.0, 0.1],
                    "radius_m": float("nan"),
                    "height_m": 0.2,
                }
            ]
        },
        {"bank_index": 10**6},
        {"bank_index": 0, "obstacles": []},
    ):
        with pytest.raises(ValueError):
            env.reset(seed=1, options=options)
        assert env.obstacles == before
    env.close()


def test_reset_replays_a_given_layout_and_a_bank_index(bank):
    env = gym.make("UCPR-Masts-v1").unwrapped
    layout = [Box((0.3, 0.0, 0.2), (0.03, 0.03, 0.2))]
    _, info = env.reset(seed=0, options={"obstacles": layout})
    assert info["obstacles"] == tuple(layout) and info["bank_index"] == -1
    j = int(np.flatnonzero(bank.split == 0)[1])  # a train layout, as the env's split
    _, info = env.reset(seed=0, options={"bank_index": j})
    assert info["obstacles"] == bank.layout(j) and info["bank_index"] == j
    env.close()


def test_a_decision_holds_the_targets_for_its_control_steps():
    env = gym.make("UCPR-Masts-v1", decision_hz=5).unwrapped
    env.reset(seed=0)
    _, _, term, trunc, info = env.step(np.zeros(6, dtype=np.float32))
    assert env.steps_per_decision == 10 and info["k"] == 10 and not (term or trunc)
    assert info["control_steps"] == 10 and info["max_tracking_error_m"] >= info["tracking_error_m"]
    # the same 10 control steps with the v0 step give the same state and the summed reward
    ref = gym.make("UCPR-Masts-v1", decision_hz=50).unwrapped
    ref.reset(seed=0)
    rewards = [ref.step(np.zeros(6, dtype=np.float32))[1] for _ in range(10)]
    env.reset(seed=0)
    _, reward, _, _, info = env.step(np.zeros(6, dtype=np.float32))
    assert reward == pytest.approx(sum(rewards), rel=1e-12)
    np.testing.assert_array_equal(info["p_m"], ref._sim.state().p_m)
    ref.close()
    env.close()


def test_reset_is_cheaper_than_generating_a_layout():
    env = gym.make("UCPR-Masts-v1").unwrapped
    env.reset(seed=0)
    t0 = time.perf_counter()
    for s in range(3):
        env.reset(seed=s)
    bank_s = (time.perf_counter() - t0) / 3
    t0 = time.perf_counter()
    env.generator.sample(np.random.default_rng(0))
    generate_s = time.perf_counter() - t0
    assert bank_s < generate_s
    env.close()


def test_default_bank_path_is_package_data():
    assert DEFAULT_BANK_PATH.name == "scenarios_v1.npz" and DEFAULT_BANK_PATH.parent.name == "data"


def _script():
    import importlib.util
    from pathlib import Path

    path = Path(__file__).resolve().parents[2] / "scripts" / "make_scenario_bank.py"
    spec = importlib.util.spec_from_file_location("make_scenario_bank", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.slow
def test_a_resumed_bank_equals_an_uninterrupted_one(tmp_path):
    """Layouts depend only on their seeds: stopping after the test split and resuming gives
    the layouts, seeds and acceptance counts of one run."""
    script = _script()
    whole, part = tmp_path / "whole.npz", tmp_path / "part.npz"
    common = ["--levels", "1", "--test", "1", "--block", "1"]
    script.main(["--out", str(whole), "--train", "2", *common])
    script.main(["--out", str(part), "--train", "0", "--test-first", *common])
    assert ScenarioBank.load(part).counts()["train"][1] == 0
    script.main(["--out", str(part), "--train", "2", "--resume", *common])
    a, b = ScenarioBank.load(whole), ScenarioBank.load(part)
    order_a, order_b = np.lexsort((a.seed, a.split)), np.lexsort((b.seed, b.split))
    np.testing.assert_array_equal(a.seed[order_a], b.seed[order_b])
    np.testing.assert_array_equal(a.obstacles[order_a], b.obstacles[order_b])
    np.testing.assert_array_equal(a.margins[order_a], b.margins[order_b])
    assert a.meta["seed_ranges"] == b.meta["seed_ranges"]
    for key in ("accepted", "planner_rejections", "geometric_rejections", "failed_seeds"):
        assert a.meta["stats"]["1"][key] == b.meta["stats"]["1"][key]


@pytest.mark.slow
def test_resuming_a_version_1_bank_appends_the_validation_layouts_after_its_rows(tmp_path):
    """The way the packaged bank got its validation split: ``--resume`` on a bank without one
    keeps its rows, in order, and appends the validation layouts from the split's first seed."""
    script = _script()
    path = tmp_path / "v1.npz"
    common = ["--levels", "1", "--train", "1", "--test", "1", "--block", "1"]
    script.main(["--out", str(path), "--validation", "0", *common])
    old = ScenarioBank.load(path)
    rows = [
        {k: getattr(old, k)[j] for k in ("level", "split", "seed", "obstacles", "margins", "plan")}
        for j in range(len(old.level))
    ]
    ranges = {k: v for k, v in old.meta["seed_ranges"].items() if not k.startswith("validation")}
    save_bank(path, rows, {**old.meta, "version": 1, "seed_ranges": ranges})  # as v1 wrote it
    script.main(["--out", str(path), "--validation", "2", "--resume", *common])
    new, n = ScenarioBank.load(path), len(old.level)
    for key in ("level", "split", "seed", "obstacles", "margins", "plan"):
        np.testing.assert_array_equal(getattr(new, key)[:n], getattr(old, key))
    assert new.split[n:].tolist() == [2, 2] and new.seed[n:].tolist() == [2_000_000, 2_000_001]
    assert new.meta["seed_ranges"]["validation_1"] == [2_000_000, 2_000_002]
    assert new.meta["version"] == 2 and new.counts()["validation"][1] == 2
