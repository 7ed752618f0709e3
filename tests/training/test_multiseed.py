"""``agents.train --seeds`` and ``agents.evaluate`` with several run folders per policy, end to
end with tiny models; bad seeds and bad run folders change nothing; the run folder's files."""

from __future__ import annotations

import csv
import re
import shlex
from pathlib import Path

import pytest
import yaml

from agents import evaluate as ev
from agents import train as tr
from tests.cli_checks import TINY_PPO
from tests.cli_checks import exit2 as _exit2

REPO = Path(__file__).resolve().parents[2]
TINY = TINY_PPO


def _config(tmp_path, **extra):
    path = tmp_path / "ppo.yaml"
    path.write_text(yaml.safe_dump({"UCPR-v0": {**TINY, **extra}}))
    return str(path)


def _train_argv(tmp_path, *extra, **cfg):
    return [
        "--env", "UCPR-v0", "--algo", "ppo", "--config", _config(tmp_path, **cfg), "-f",
        str(tmp_path / "runs"), "--no-progress", "--env-kwargs", "speed=16", *extra,
    ]  # fmt: skip


@pytest.mark.parametrize(
    ("text", "seeds"),
    [("0-4", [0, 1, 2, 3, 4]), ("0,2,5", [0, 2, 5]), ("3", [3]), ("0-2, 10", [0, 1, 2, 10])],
)
def test_parse_seeds(text, seeds):
    assert tr.parse_seeds(text) == seeds


@pytest.mark.parametrize(
    ("seeds", "match"),
    [
        ("4-0", "is empty"),
        ("a-b", "expected seeds"),
        ("-1", "expected seeds"),
        ("0,,2", "expected seeds"),
        ("0-2,1", "appears twice"),
        ("0-1000", "more than 100 seeds"),
        ("4294967290", "must be an integer in 0…4294966293"),  # out of range for n_envs 2
    ],
)
def test_bad_seeds_one_line_and_nothing_trained(tmp_path, capsys, seeds, match):
    err = _exit2(tr.main, _train_argv(tmp_path, "--seeds", seeds), capsys)
    assert match in err and "--seeds" in err, err
    assert not (tmp_path / "runs").exists()


def test_seeds_and_seed_or_resume_exclude_each_other(tmp_path, capsys):
    assert "not allowed with" in _exit2(
        tr.main, _train_argv(tmp_path, "--seeds", "0-1", "--seed", "3"), capsys
    )
    assert "cannot --resume" in _exit2(
        tr.main, _train_argv(tmp_path, "--seeds", "0-1", "--resume", str(tmp_path)), capsys
    )
    assert not (tmp_path / "runs").exists()


def test_two_seeds_trained_and_evaluated_as_one_policy(tmp_path, capsys):
    argv = _train_argv(tmp_path, "--seeds", "0,5", "--eval-freq", "64", "--eval-episodes", "1")
    assert tr.main(argv) == 0
    runs = [tmp_path / "runs" / "ppo" / f"UCPR-v0_{k}" for k in (1, 2)]
    out = capsys.readouterr().out
    assert f"2 runs (seeds 0, 5): {runs[0]} {runs[1]}" in out
    for run, seed in zip(runs, (0, 5), strict=True):
        assert yaml.safe_load((run / "config.yml").read_text())["seed"] == seed
        words = shlex.split((run / "command.txt").read_text())
        assert "--seeds" not in words and words[words.index("--seed") + 1] == str(seed)
    # one policy of 2 seeds with a label, the first seed alone, and one baseline
    ev_out = tmp_path / "eval"
    argv = ["--env", "UCPR-v0", "--model", f"PPO x2={runs[0]}", str(runs[1]), "--model"]
    argv += [str(runs[0]), "--baselines", "zero", "--episodes", "2", "--out", str(ev_out)]
    assert ev.main(argv) == 0
    with open(ev_out / "results.csv", newline="") as fh:
        results = {r["policy"]: r for r in csv.DictReader(fh)}
    assert list(results) == ["PPO x2", "ppo:UCPR-v0_1", "zero"]
    assert [results[p]["seeds"] for p in results] == ["2", "1", "1"]
    assert results["PPO x2"]["interval"] == "across training seeds"
    assert results["zero"]["interval"] == "over evaluation episodes"
    with open(ev_out / "seeds.csv", newline="") as fh:
        seeds = list(csv.DictReader(fh))
    assert [(r["policy"], r["training_seed"]) for r in seeds] == [
        ("PPO x2", "0"), ("PPO x2", "5"), ("ppo:UCPR-v0_1", "0"), ("zero", ""),
    ]  # fmt: skip
    # the single-seed policy is seed 0 of the pair: same episodes, same per-seed means
    assert seeds[0]["rms_error_m"] == seeds[2]["rms_error_m"]
    # with 2 seeds the IQM is the mean of the two per-seed means
    two = [float(r["rms_error_m"]) for r in seeds[:2]]
    assert float(results["PPO x2"]["rms_error_m"]) == pytest.approx(sum(two) / 2)
    with open(ev_out / "episodes.csv", newline="") as fh:
        episodes = list(csv.DictReader(fh))
    assert len(episodes) == 4 * 2 and {e["run"] for e in episodes[:4]} == set(map(str, runs))
    text = (ev_out / "results.md").read_text()
    assert "| PPO x2 | 2 | 2 | seeds |" in text and "evaluation seeds: 10000–10001" in text
    assert "command: `ucpr evaluate --env UCPR-v0 --model 'PPO x2=" in text
    for png in ("learning_curve", "intervals", "tracking_error", "cables", "path_3d"):
        assert (ev_out / f"{png}.png").read_bytes()[:4] == b"\x89PNG"


def test_bad_run_folders_one_line_and_nothing_written(tmp_path, capsys):
    not_run = tmp_path / "not_a_run"
    not_run.mkdir()
    mixed = []
    for name, env in (("a", "UCPR-v0"), ("b", "UCPR-Masts-v0")):
        (tmp_path / name).mkdir()
        (tmp_path / name / "model.zip").write_bytes(b"")
        (tmp_path / name / "config.yml").write_text(yaml.safe_dump({"env": env, "algo": "ppo"}))
        mixed.append(str(tmp_path / name))
    out = tmp_path / "eval"
    base = ["--env", "UCPR-v0", "--episodes", "1", "--out", str(out)]
    assert "no model at" in _exit2(ev.main, [*base, "--model", str(not_run)], capsys)
    assert "different env ids" in _exit2(ev.main, [*base, "--model", *mixed], capsys)
    assert "empty label" in _exit2(ev.main, [*base, "--model", f"={mixed[0]}"], capsys)
    assert not out.exists()


def test_run_folder_files_are_the_ones_the_readme_promises(tmp_path):
    readme = (REPO / "docs" / "training.md").read_text()  # the training guide
    always = re.search(r"Every run folder `runs/<algo>/<env>_<k>/` holds (.*?);", readme, re.S)
    assert always, "README: the run folder's files"
    promised = re.findall(r"`([\w.]+/?)`", always.group(1))
    assert {"model.zip", "config.yml", "command.txt", "checkpoints/", "monitor/"} <= set(promised)
    assert "only with `--eval-freq N` > 0" in readme and "only when normalising" in readme
    # no evaluation, no normalisation: the files promised always, and not the conditional ones
    assert tr.main(_train_argv(tmp_path, "--eval-freq", "0", normalize=False)) == 0
    run = tmp_path / "runs" / "ppo" / "UCPR-v0_1"
    for name in promised:
        assert (run / name.rstrip("/")).exists(), name
    for name in ("evaluations.npz", "best_model.zip", "vecnormalize.npz", "vecnormalize.pkl"):
        assert not (run / name).exists(), name
