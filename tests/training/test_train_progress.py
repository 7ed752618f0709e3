"""``ucpr train``'s progress bar: on stderr by default (stdout stays what a pipe reads: the
run folder), none with ``--no-progress``."""

from __future__ import annotations

import pytest
import yaml

from tests.cli_checks import TINY_PPO
from ucpr_gym.cli import main


@pytest.mark.parametrize("quiet", [False, True])
def test_train_shows_its_step_bar_on_stderr_unless_no_progress(tmp_path, capsys, quiet):
    config = tmp_path / "ppo.yaml"
    config.write_text(yaml.safe_dump({"UCPR-v0": TINY_PPO}))
    argv = ["train", "--env", "UCPR-v0", "--algo", "ppo", "--config", str(config)]
    argv += ["-f", str(tmp_path / "runs"), "--eval-freq", "0"]
    assert main(argv + (["--no-progress"] if quiet else [])) == 0
    out, err = capsys.readouterr()
    assert str(tmp_path / "runs" / "ppo" / "UCPR-v0_1") in out
    assert "step/s" not in out and "100%" not in out and "━" not in out  # no bar on stdout
    if quiet:
        assert "step/s" not in err and "100%" not in err
    else:  # tqdm's bar, counted in env steps, to the end of the budget
        assert "ppo: 100%" in err and "step/s" in err
