"""The scripts in examples/ run and print what examples/README.md promises."""

from __future__ import annotations

import importlib.util
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"


def _run(script: str, *args: str) -> str:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.run(
        [sys.executable, str(EXAMPLES / script), *args],
        capture_output=True,
        text=True,
        cwd=ROOT,
        env=env,
        check=False,
    )
    assert proc.returncode == 0, proc.stderr
    return proc.stdout


def test_random_rollout_prints_one_episode_per_env_with_the_info_metrics():
    out = _run("random_rollout.py", "--seed", "3").splitlines()
    assert [line.split(":")[0] for line in out] == ["UCPR-v0", "UCPR-Masts-v1"]
    for line, extra in zip(out, ("rms_tracking_error_m", "min_clearance_m"), strict=True):
        fields = dict(f.split("=") for f in line.split(": ", 1)[1].split())
        assert int(fields["length"]) >= 1 and float(fields["return"]) <= 0
        assert float(fields["max_tracking_error_m"]) > 0 and extra in fields
        assert fields["is_success"] in {"True", "False"}
    assert _run("random_rollout.py", "--seed", "3").splitlines() == out


_PPO_ARGS = ("--num-envs", "4", "--num-steps", "16", "--total-timesteps", "128")
_LINE = re.compile(
    r"iteration=(\d+) global_step=(\d+) sps=\d+ (episodes=\d+(?: return=\S+ length=\S+)?) "
    r"v_loss=\S+"
)


def _ppo(*args: str) -> list[tuple[str, ...]]:
    lines = _run("cleanrl_ppo.py", *_PPO_ARGS, *args).splitlines()
    matches = [_LINE.fullmatch(line) for line in lines]
    assert all(matches), lines
    return [m.groups() + (line.rsplit(" ", 1)[1],) for m, line in zip(matches, lines, strict=True)]


def test_cleanrl_ppo_runs_reports_returns_and_is_deterministic():
    pytest.importorskip("torch")
    first = _ppo("--seed", "5", "--max-episode-steps", "10")
    assert [(i, s) for i, s, *_ in first] == [("1", "64"), ("2", "128")]
    # Episodes of 10 steps plus the autoreset step: 4 end in the first 16 steps, 8 in the next.
    assert [ep.split(" ")[0] for _, _, ep, _ in first] == ["episodes=4", "episodes=8"]
    assert all(" return=-" in ep for _, _, ep, _ in first)
    assert _ppo("--seed", "5", "--max-episode-steps", "10") == first
    assert _ppo("--seed", "6", "--max-episode-steps", "10") != first


def test_cleanrl_ppo_rejects_a_bad_flag_in_one_line():
    pytest.importorskip("torch")
    proc = subprocess.run(
        [sys.executable, str(EXAMPLES / "cleanrl_ppo.py"), "--num-envs", "0"],
        capture_output=True,
        text=True,
        env={**os.environ, "PYTHONPATH": str(ROOT)},
        check=False,
    )
    assert proc.returncode == 2 and "--num-envs must be >= 1, got 0" in proc.stderr


def _ppo_module():
    pytest.importorskip("torch")
    spec = importlib.util.spec_from_file_location("cleanrl_ppo", EXAMPLES / "cleanrl_ppo.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.parametrize("terminated", [True, False])
def test_gae_does_not_bootstrap_across_the_next_step_autoreset(terminated):
    """Step 0 ends an episode, step 1 is the autoreset step: step 0's advantage is its reward
    (plus, when truncated, the discounted value of the last observation, stored at step 1)
    and nothing of steps 1 and 2 leaks into it."""
    import torch  # optional: torch

    ppo = _ppo_module()
    rewards = torch.tensor([[1.0], [0.0], [5.0]])
    values = torch.tensor([[0.5], [2.0], [3.0]])
    done = torch.tensor([[1.0], [0.0], [0.0]])
    term = done if terminated else torch.zeros_like(done)
    adv = ppo.advantages(rewards, values, torch.tensor([7.0]), term, done, 0.9, 0.8)
    expected = 1.0 - 0.5 + (0.0 if terminated else 0.9 * 2.0)
    assert adv[0, 0].item() == pytest.approx(expected)
    assert adv[2, 0].item() == pytest.approx(5.0 + 0.9 * 7.0 - 3.0)


_SBX_LINE = re.compile(r"iteration=(\d+) global_step=(\d+) sps=\d+ episodes=\d+(?: return=\S+)?")


def test_sbx_ppo_trains_a_few_iterations_and_runs_an_episode():
    pytest.importorskip("sbx", reason="SBX (the jax extra: pip install 'ucpr_gym[jax]') absent")
    out = _run("sbx_ppo.py", "--num-envs", "4", "--num-steps", "16", "--total-timesteps", "128")
    *iterations, last = out.splitlines()
    matches = [_SBX_LINE.fullmatch(line) for line in iterations]
    assert all(matches), iterations
    assert [m.groups() for m in matches] == [("1", "64"), ("2", "128")]
    episode = re.fullmatch(r"deterministic episode: return=(\S+) rms_tracking_error_mm=(\S+)", last)
    assert episode, last
    assert float(episode[1]) < 0 and float(episode[2]) > 0
