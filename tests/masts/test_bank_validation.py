"""The scenario bank is validated on load: a corrupt entry (unknown obstacle kind, NaN/inf in a
plan, margins or layout, wrong shapes, counts or sizes) is one line naming the file and the
entry, not layouts silently used as they are; a directory given as the bank says so."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import ucpr_gym  # noqa: F401 - registers the ids
from ucpr_gym.masts.scenario_bank import DEFAULT_BANK_PATH, ScenarioBank


@pytest.fixture(scope="module")
def arrays():
    with np.load(DEFAULT_BANK_PATH) as z:
        return {k: z[k] for k in z.files}


def _level_1(arrays) -> int:
    return int(np.flatnonzero(arrays["level"] == 1)[5])


def _corrupt(arrays, case: str) -> tuple[dict, str]:
    out = {k: v.copy() for k, v in arrays.items()}
    j = _level_1(arrays)
    if case == "unknown_kind":
        out["obstacles"][j, 0, 0] = 7
        return out, f"layout {j}: unknown obstacle kind"
    if case == "nan_plan":
        out["plan"][j, 3, 2] = np.nan
        return out, f"layout {j}: non-finite plan"
    if case == "inf_plan":
        out["plan"][j, 0, 0] = np.inf
        return out, f"layout {j}: non-finite plan"
    if case == "nan_margin":
        out["margins"][j, 1] = np.nan
        return out, f"layout {j}: non-finite margins"
    if case == "inf_layout":
        out["obstacles"][j, 0, 2] = -np.inf
        return out, f"layout {j}: non-finite obstacle parameters"
    if case == "count":
        out["obstacles"][j, 1] = out["obstacles"][j, 0]  # two obstacles on a level-1 layout
        return out, f"layout {j}: obstacle count differs from its level"
    if case == "size":
        out["obstacles"][j, 0, 4] = -0.03
        return out, f"layout {j}: an obstacle size <= 0"
    if case == "level":
        out["level"][j] = 9
        return out, f"layout {j}: level not in"
    if case == "split":
        out["split"][j] = 3
        return out, f"layout {j}: split not one of 0 (train), 1 (test), 2 (validation)"
    if case == "plan_shape":
        out["plan"] = out["plan"][:, :, :5]
        return out, "array 'plan' has shape"
    if case == "obstacle_shape":
        out["obstacles"] = out["obstacles"][:, :2]
        return out, "array 'obstacles' has shape"
    if case == "lengths":
        out["seed"] = out["seed"][:-1]
        return out, "array 'seed' has shape"
    if case == "dtype":
        out["plan"] = out["plan"].astype("U8")
        return out, "array 'plan' has dtype"
    raise AssertionError(case)


CASES = ["unknown_kind", "nan_plan", "inf_plan", "nan_margin", "inf_layout", "count", "size",
         "level", "split", "plan_shape", "obstacle_shape", "lengths", "dtype"]  # fmt: skip


@pytest.mark.parametrize("case", CASES)
def test_a_corrupt_entry_is_one_line_naming_the_file_and_the_entry(tmp_path, arrays, case):
    bad, match = _corrupt(arrays, case)
    path = tmp_path / f"{case}.npz"
    np.savez_compressed(path, **bad)
    with pytest.raises(ValueError) as exc:
        ScenarioBank.load(path)
    msg = str(exc.value)
    assert "\n" not in msg and f"{path} is corrupt" in msg and match in msg, msg
    assert "make_scenario_bank" in msg
    with pytest.raises(ValueError, match=f"{case}.npz is corrupt"):
        gym.make("UCPR-Masts-v1", bank=str(path))


def test_a_directory_as_the_bank_says_it_is_a_directory(tmp_path):
    with pytest.raises(ValueError, match=f"scenario bank {tmp_path} is a directory, not a bank"):
        ScenarioBank.load(tmp_path)
    with pytest.raises(ValueError, match="is a directory"):
        gym.make("UCPR-Masts-v1", bank=str(tmp_path))
