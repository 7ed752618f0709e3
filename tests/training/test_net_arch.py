"""``policy_kwargs.net_arch`` is range-checked when a config or a tune space is read: a width
that is no positive integer, an absurd width (10**9 would allocate gigabytes), an unknown
network of the mapping form, each refused in one line naming the value, before anything is
built; the list and mapping forms SB3 accepts (``[]``: a linear policy) still load."""

from __future__ import annotations

import pytest
import yaml

pytest.importorskip("stable_baselines3")

from tests.cli_checks import TINY_PPO, exit2  # noqa: E402
from tests.training.test_tune_hostile import _params, _tune  # noqa: E402
from ucpr_gym.config_io import ConfigError  # noqa: E402
from ucpr_gym.training.sb3.factory import load_hyperparams  # noqa: E402
from ucpr_gym.training.sb3.hyperparam_ranges import MAX_LAYER_WIDTH  # noqa: E402

BAD = {
    "zero": ([64, 0], "layer width 0 is not in 1..4096 (in [64, 0])"),
    "negative": ([-8], "layer width -8 is not in 1..4096 (in [-8])"),
    "float": ([64.5], "layer width 64.5 is not an integer (in [64.5])"),
    "string": (["64"], "layer width '64' is not an integer"),
    "bool": ([True], "layer width True is not an integer"),
    "absurd": ([10**9], f"layer width {10**9} is not in 1..{MAX_LAYER_WIDTH}"),
    "not a list": (64, "must be a list of layer widths, got 64"),
    "too deep": ([8] * 65, "has 65 layers, at most 64 allowed"),
    "dict zero": ({"pi": [64], "vf": [0]}, "vf layer width 0 is not in 1..4096"),
    "dict absurd": ({"pi": [10**9], "vf": [64]}, f"pi layer width {10**9} is not in"),
    "dict unknown": ({"pi": [64], "critic": [64]}, "names network 'critic', not one of pi, vf, qf"),
    "dict empty": ({}, "must name its networks (pi, vf, qf), got {}"),
    "dict not list": ({"pi": 64}, "pi must be a list of layer widths, got 64"),
}
GOOD = [[], [8], [64, 64], [MAX_LAYER_WIDTH], {"pi": [8], "vf": [16, 16]}, {"pi": [], "vf": []}]


def _config(tmp_path, net_arch, algo="ppo"):
    path = tmp_path / f"{algo}.yaml"
    section = {**TINY_PPO, "policy_kwargs": {"net_arch": net_arch}}
    path.write_text(yaml.safe_dump({"UCPR-v0": section}))
    return path


@pytest.mark.parametrize("case", BAD)
def test_a_bad_net_arch_is_refused_when_the_config_is_read(tmp_path, case):
    value, message = BAD[case]
    path = _config(tmp_path, value)
    with pytest.raises(ConfigError) as exc:
        load_hyperparams(path, "ppo", "UCPR-v0")
    err = str(exc.value)
    assert "\n" not in err and f"{path}: UCPR-v0.policy_kwargs.net_arch " in err, err
    assert message in err, err


@pytest.mark.parametrize("value", GOOD, ids=str)
def test_the_net_arch_forms_sb3_accepts_still_load(tmp_path, value):
    _, res = load_hyperparams(_config(tmp_path, value), "ppo", "UCPR-v0")
    assert res["policy_kwargs"]["net_arch"] == value


def test_the_critics_mapping_of_an_off_policy_algorithm_loads(tmp_path):
    path = tmp_path / "sac.yaml"
    arch = {"pi": [8], "qf": [8, 8]}
    path.write_text(
        yaml.safe_dump({"UCPR-v0": {"n_timesteps": 64, "policy_kwargs": {"net_arch": arch}}})
    )
    assert load_hyperparams(path, "sac", "UCPR-v0")[1]["policy_kwargs"]["net_arch"] == arch


def test_train_refuses_an_absurd_width_before_any_folder(tmp_path, capsys):
    from ucpr_gym.cli.train import main

    argv = ["--env", "UCPR-v0", "--algo", "ppo", "--config", str(_config(tmp_path, [10**9])),
            "-f", str(tmp_path / "runs"), "--eval-freq", "0", "--no-progress"]  # fmt: skip
    err = exit2(main, argv, capsys)
    assert f"net_arch layer width {10**9} is not in 1..{MAX_LAYER_WIDTH}" in err, err
    assert not (tmp_path / "runs").exists()


def test_a_tune_space_with_a_bad_net_arch_choice_is_refused(tmp_path, capsys):
    space = "  policy_kwargs.net_arch: {distribution: categorical, choices: [[64, 64], [0]]}\n"
    err = _tune(tmp_path, _params(space), capsys)
    assert "policy_kwargs.net_arch layer width 0 is not in 1..4096 (in [0])" in err, err
