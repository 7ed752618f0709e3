"""What docs/environments.md says about a refused first reset under Gymnasium's
``PassiveEnvChecker``: the next ``step`` fails inside the checker (Gymnasium 1.4; when a
Gymnasium release fixes it this test fails, and the page is to be updated), and both ways
around it the page gives step normally, on every env id."""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import pytest

import ucpr_gym

DOC = Path(__file__).resolve().parents[2] / "docs" / "environments.md"
#: A reset option no env takes.
BAD = {"not_an_option": 1}


def _refused_first_reset(env: gym.Env) -> None:
    with pytest.raises(ValueError, match="unknown reset option"):
        env.reset(seed=0, options=BAD)


@pytest.mark.parametrize("env_id", ucpr_gym.ENV_IDS)
def test_a_refused_first_reset_breaks_the_next_step_in_the_checker(env_id):
    env = gym.make(env_id)
    try:
        _refused_first_reset(env)
        env.reset(seed=0)
        with pytest.raises(TypeError, match="cannot unpack non-iterable NoneType"):
            env.step(env.action_space.sample())
        env.unwrapped.step(env.action_space.sample())  # the env itself is fine
    finally:
        env.close()


@pytest.mark.parametrize("env_id", ucpr_gym.ENV_IDS)
def test_the_documented_ways_around_it_step_normally(env_id):
    unchecked = gym.make(env_id, disable_env_checker=True)
    try:
        _refused_first_reset(unchecked)
        unchecked.reset(seed=0)
        unchecked.step(unchecked.action_space.sample())
    finally:
        unchecked.close()
    broken = gym.make(env_id)
    _refused_first_reset(broken)
    broken.close()
    again = gym.make(env_id)  # made anew
    try:
        again.reset(seed=0)
        again.step(again.action_space.sample())
    finally:
        again.close()


def test_the_page_gives_the_reproduction_and_the_ways_around_it():
    text = DOC.read_text()
    assert "## A refused first reset and Gymnasium's passive checker" in text
    assert "TypeError: cannot unpack non-iterable NoneType object" in text
    assert "disable_env_checker=True" in text and "make the env again" in text
