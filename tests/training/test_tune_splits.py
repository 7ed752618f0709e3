"""``ucpr tune`` on a scenario-bank env (``UCPR-Masts-v1``): a trial trains on its config's
split (train) and is scored on the validation split only, on the batched backend."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("optuna")
pytest.importorskip("stable_baselines3")

from ucpr_gym.cli.tune import main as tune_main  # noqa: E402
from ucpr_gym.envs.masts.v1 import UcprMastsV1Env  # noqa: E402
from ucpr_gym.masts.scenario_bank import ScenarioBank  # noqa: E402
from ucpr_gym.training.evaluate.policies import BATCHED  # noqa: E402
from ucpr_gym.training.tune import trial as tune_trial  # noqa: E402

# A tiny PPO: 2 envs x 8 steps per rollout, two rollouts, two validation episodes per check.
BASE = """\
UCPR-Masts-v1:
  n_timesteps: 32
  policy: MlpPolicy
  n_envs: 2
  n_steps: 8
  batch_size: 16
  n_epochs: 1
  policy_kwargs: {net_arch: [8], log_std_init: -2.0}
"""
SPACE = """\
base: base.yaml
validation: {seed: 5000, episodes: 2, evaluations: 2}
params:
  learning_rate: {distribution: float, low: 1.0e-4, high: 1.0e-3, log: true}
"""


def test_a_trial_trains_on_train_layouts_and_validates_on_validation_layouts_only(
    tmp_path, capsys, monkeypatch
):
    (tmp_path / "base.yaml").write_text(BASE)
    (tmp_path / "space.yaml").write_text(SPACE)
    seen: dict[str, list[tuple[str, int]]] = {"training": [], "validation": []}
    phase = ["training"]
    real_draw, real_evaluate = UcprMastsV1Env._episode_obstacles, tune_trial.evaluate_policies

    def recording_draw(self, options, rng):  # every layout a reset draws, by phase
        obstacles = real_draw(self, options, rng)
        seen[phase[0]].append((self.split, self._bank_index))
        return obstacles

    def validating(*args, **kwargs):
        assert kwargs["backend"] == BATCHED
        phase[0] = "validation"
        try:
            return real_evaluate(*args, **kwargs)
        finally:
            phase[0] = "training"

    monkeypatch.setattr(UcprMastsV1Env, "_episode_obstacles", recording_draw)
    monkeypatch.setattr(tune_trial, "evaluate_policies", validating)
    argv = ["--env", "UCPR-Masts-v1", "--algo", "ppo", "-n", "32", "--space",
            str(tmp_path / "space.yaml"), "-f", str(tmp_path / "runs"), "--n-trials", "1",
            "--pruner", "none", "--no-progress"]  # fmt: skip
    assert tune_main(argv) == 0, capsys.readouterr().err
    bank = ScenarioBank.load()
    for phase_name, split, code in (("training", "train", 0), ("validation", "validation", 2)):
        draws = seen[phase_name]
        assert draws and {s for s, _ in draws} == {split}, (phase_name, draws)
        indices = np.array([j for _, j in draws])
        assert np.all(bank.split[indices] == code), (phase_name, indices)
    # one intermediate and one final validation of 2 episodes each (and the batched backend's
    # autoreset draws a layout at the end of each episode too)
    assert len(seen["validation"]) == 8
