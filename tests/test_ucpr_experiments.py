"""The UCPR-v0 experiment files: the residual config and the error-budget script's cases."""

from __future__ import annotations

import importlib.util
from dataclasses import fields
from pathlib import Path

import pytest

from ucpr_gym.envs.randomization import Randomization
from ucpr_gym.training.factory import load_hyperparams

REPO = Path(__file__).resolve().parents[1]


def _script(name: str):
    spec = importlib.util.spec_from_file_location(name, REPO / "scripts" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_native_residual_config_loads_for_ppo():
    raw, res = load_hyperparams(
        REPO / "configs/agents/ppo_ucpr_cascade_native.yaml", "ppo", "UCPR-v0"
    )
    assert res["residual_on"] == "cascade" and res["n_envs"] == 64
    assert res["n_steps"] * res["n_envs"] % res["batch_size"] == 0  # whole minibatches
    assert raw["learning_rate"] == 3.0e-4  # constant: a checkpoint is a shorter run


def test_error_budget_cases_randomise_one_factor_each():
    budget = _script("ucpr_error_budget")
    cases = budget._cases()
    none, default = Randomization.none(), Randomization()
    assert Randomization.from_config(cases["none"]) == none
    assert Randomization.from_config(cases["default"]) == default
    for name, value in cases.items():
        if not name.startswith("only "):
            continue
        factor = name.removeprefix("only ")
        drawn = Randomization.from_config(value)
        differs = {
            f.name for f in fields(Randomization) if getattr(drawn, f.name) != getattr(none, f.name)
        }
        expected = {factor, "vibration_freq_hz"} if factor == "vibration_amplitude_m" else {factor}
        assert differs == expected, name
    assert len([n for n in cases if n.startswith("only ")]) == len(fields(Randomization)) - 1


@pytest.mark.parametrize("text", ["10000-10019", "5-2"])
def test_error_budget_refuses_held_out_or_empty_seeds(text):
    with pytest.raises(SystemExit):
        _script("ucpr_error_budget")._seeds(text)
