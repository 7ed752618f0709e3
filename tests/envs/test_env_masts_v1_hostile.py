"""Hostile arguments of ``UCPR-Masts-v1``: ``decision_hz`` that would overflow or that is not a
number (a string, a bool), ``bank_index`` given as a bool, and a bank layout of another split
(train, test, validation) replayed without the explicit ``any_split`` opt-in."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import ucpr_gym  # noqa: F401 - registers the ids

ID = "UCPR-Masts-v1"


@pytest.mark.parametrize(
    ("value", "match"),
    [
        (1e-300, "decision_hz must divide control_hz=50"),  # was OverflowError
        (1e-9, "decision_hz must divide control_hz=50"),
        ("2", "decision_hz must be a positive number, got '2'"),
        (True, "decision_hz must be a positive number, got True"),
        (np.bool_(True), "decision_hz must be a positive number"),
        (float("nan"), "decision_hz must be a positive number, got nan"),
    ],
)
def test_bad_decision_hz_is_one_line(value, match):
    with pytest.raises(ValueError, match=match) as exc:
        gym.make(ID, decision_hz=value)
    assert "\n" not in str(exc.value)


@pytest.fixture(scope="module")
def train_env():
    env = gym.make(ID)
    yield env
    env.close()


def test_bank_index_must_be_an_int_not_a_bool(train_env):
    for index in (True, np.bool_(False), 1.0, "3"):
        with pytest.raises(ValueError, match="options\\['bank_index'\\] must be an int"):
            train_env.reset(seed=0, options={"bank_index": index})


def test_a_layout_of_the_other_split_needs_the_explicit_opt_in(train_env):
    bank = train_env.unwrapped.bank
    test_j = int(np.flatnonzero(bank.split == 1)[0])
    train_j = int(np.flatnonzero(bank.split == 0)[0])
    with pytest.raises(ValueError, match=f"bank_index'\\]={test_j} is a test layout.*any_split"):
        train_env.reset(seed=0, options={"bank_index": test_j})
    _, info = train_env.reset(seed=0, options={"bank_index": test_j, "any_split": True})
    assert info["bank_index"] == test_j and info["obstacles"] == bank.layout(test_j)
    _, info = train_env.reset(seed=0, options={"bank_index": train_j})
    assert info["bank_index"] == train_j
    test_env = gym.make(ID, split="test")
    try:
        with pytest.raises(ValueError, match="is a train layout and this env's split is 'test'"):
            test_env.reset(seed=0, options={"bank_index": train_j})
    finally:
        test_env.close()


def test_a_validation_env_replays_only_validation_layouts_unless_asked(train_env):
    bank = train_env.unwrapped.bank
    val_j = int(np.flatnonzero(bank.split == 2)[0])
    val_env = gym.make(ID, split="validation")
    try:
        for code, name in ((0, "train"), (1, "test")):
            j = int(np.flatnonzero(bank.split == code)[0])
            with pytest.raises(ValueError, match=f"={j} is a {name} layout and this env's split "
                               "is 'validation'"):  # fmt: skip
                val_env.reset(seed=0, options={"bank_index": j})
            _, info = val_env.reset(seed=0, options={"bank_index": j, "any_split": True})
            assert info["bank_index"] == j
        _, info = val_env.reset(seed=0, options={"bank_index": val_j})
        assert info["bank_index"] == val_j and info["obstacles"] == bank.layout(val_j)
    finally:
        val_env.close()
    with pytest.raises(ValueError, match=f"={val_j} is a validation layout and this env's split "
                       "is 'train'"):  # fmt: skip
        train_env.reset(seed=0, options={"bank_index": val_j})


def test_any_split_is_a_bool_and_goes_with_a_bank_index(train_env):
    with pytest.raises(ValueError, match="any_split'\\] must be True or False"):
        train_env.reset(seed=0, options={"bank_index": 0, "any_split": "yes"})
    with pytest.raises(ValueError, match="any_split'\\] goes with options\\['bank_index'\\]"):
        train_env.reset(seed=0, options={"any_split": True})
