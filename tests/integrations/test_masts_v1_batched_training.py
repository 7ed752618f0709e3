"""``ucpr train`` on ``UCPR-Masts-v1`` runs on its batched backend by default, and
``ucpr evaluate --backend batched`` scores a model as the PyBullet env does."""

from __future__ import annotations

import pytest
import yaml

pytest.importorskip("stable_baselines3")

from agents import evaluate as ev  # noqa: E402
from agents import train as tr  # noqa: E402
from tests.integrations.test_vector_sb3_hook import PPO_TINY as SB3_TINY  # noqa: E402
from tests.vector_equivalence import assert_episode_rows_close  # noqa: E402
from ucpr_gym.training.sb3.native_vec import default_vec_env  # noqa: E402

PPO_TINY = {**SB3_TINY, "n_timesteps": 64, "n_steps": 32, "batch_size": 32}


def test_train_on_the_batched_backend_and_evaluate_on_both_backends(tmp_path):
    assert default_vec_env("UCPR-Masts-v1") == "native"
    config = tmp_path / "ppo.yaml"
    config.write_text(yaml.safe_dump({"UCPR-Masts-v1": PPO_TINY}))
    run = tr.train(
        "UCPR-Masts-v1",
        "ppo",
        config,
        log_folder=tmp_path / "runs",
        progress_bar=False,
        eval_freq=0,
    )
    assert yaml.safe_load((run / "config.yml").read_text())["vec_env"] == "native"
    assert (run / "monitor" / "native.monitor.csv").is_file()
    rows = {}
    for backend in ("pybullet", "batched"):
        out = tmp_path / backend
        argv = ["--env", "UCPR-Masts-v1", "--model", str(run), "--episodes", "2"]
        argv += ["--out", str(out), "--backend", backend, "--baselines", "none"]
        assert ev.main(argv) == 0
        rows[backend] = (out / "episodes.csv").read_text()
    assert len(rows["batched"].splitlines()) == 3
    assert_episode_rows_close(rows["pybullet"], rows["batched"])
