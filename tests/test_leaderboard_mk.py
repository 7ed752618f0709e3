"""``scripts/leaderboard.mk``, the recipe of the leaderboard's learned rows: every command its dry
run prints is one the CLI accepts, with files that exist, on the protocol's budgets and seeds;
its sweeps are exactly the shipped leaderboard spaces; without a database it stops before writing
anything."""

from __future__ import annotations

import csv
import re
import shlex
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
import yaml

from ucpr_gym.cli.evaluate import build_parser as evaluate_parser
from ucpr_gym.cli.imitate import build_parser as imitate_parser
from ucpr_gym.cli.oracle_student import build_parser as student_parser
from ucpr_gym.cli.train import build_parser as train_parser
from ucpr_gym.cli.tune import build_parser as tune_parser
from ucpr_gym.config_io import load_yaml
from ucpr_gym.evaluation.leaderboard import PROTOCOLS

ROOT = Path(__file__).resolve().parents[1]
MK = ROOT / "scripts" / "leaderboard.mk"
PARSERS = {
    "train": train_parser,
    "evaluate": evaluate_parser,
    "tune": tune_parser,
    "imitate": imitate_parser,
    "oracle-student": student_parser,
}

pytestmark = pytest.mark.skipif(shutil.which("make") is None, reason="needs make")


def _dry_run(tmp_path: Path, *goal: str) -> list[list[str]]:
    """The ``ucpr`` commands of ``make -n`` (redirections and the stamp lines dropped)."""
    out = subprocess.run(
        ["make", "-n", "-f", str(MK), f"OUT={tmp_path / 'out'}", *goal],
        cwd=ROOT,
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    commands = []
    for line in out.replace("\\\n", " ").splitlines():  # a recipe line continued with '\\'
        line = re.split(r">|\|\|", line.replace("$(ls -d", ""), maxsplit=1)[0]
        words = shlex.split(line.replace("| sort)", ""))
        if "ucpr" in words:
            commands.append(words[words.index("ucpr") + 1 :])
    return commands


def _parsed(words: list[str]):
    verb, *args = words
    args = [a for a in args if "*" not in a]  # the run folders a glob finds after training
    args = [a.replace("$seed", "0") for a in args]  # a shell loop's seed (checked by its test)
    if verb == "evaluate":
        args[args.index("--model") + 1 : args.index("--model") + 1] = ["RUN"]
    return verb, PARSERS[verb]().parse_args(args)


def test_rows_are_five_seeds_of_each_tuned_config_at_its_protocols_budget(tmp_path):
    commands = [_parsed(w) for w in _dry_run(tmp_path, "rows")]
    trains = [a for verb, a in commands if verb == "train"]
    evaluations = [a for verb, a in commands if verb == "evaluate"]
    tuned = [p for p in _tuned() if p.name[: -len("_tuned.yaml")] not in _pending()]
    assert tuned, "no tuned config is shipped"
    assert sorted(str(a.config) for a in trains) == sorted(
        2 * [p.relative_to(ROOT).as_posix() for p in tuned]
    )  # each tuned config, its seeds in two halves
    assert len(evaluations) == len(tuned)
    seeds = {}
    for args in trains:
        assert args.n_timesteps == PROTOCOLS[args.env].budget_steps
        seeds.setdefault((args.env, args.algo), []).extend(args.seeds)
    assert all(sorted(s) == [1000, 1100, 1200, 1300, 1400] for s in seeds.values()), seeds
    for args in evaluations:
        assert args.episodes == PROTOCOLS[args.env].episodes
        assert args.backend == "batched" and (args.env, args.policy_name) in seeds


def _tuned() -> list[Path]:
    return sorted((ROOT / "configs" / "agents" / "leaderboard").glob("*_tuned.yaml"))


def _pending() -> set[str]:
    """The learners the recipe marks as not yet run at the budget (``PENDING ?= …``)."""
    return set(re.search(r"^PENDING \?=(.*)$", MK.read_text(), re.MULTILINE).group(1).split())


def test_every_tuned_learner_has_its_leaderboard_row_unless_pending():
    assert _pending() <= {p.name[: -len("_tuned.yaml")] for p in _tuned()}
    for path in _tuned():
        env_id = next(iter(yaml.safe_load(path.read_text())))
        board = ROOT / "docs" / "results" / f"leaderboard_{env_id}.csv"
        with board.open(newline="") as f:
            names = {r["train_config"]: r for r in csv.DictReader(f)}
        row = names.get(path.relative_to(ROOT).as_posix())
        if path.name[: -len("_tuned.yaml")] in _pending():
            assert row is None, f"{path.name} has a row: remove it from PENDING"
            continue
        assert row is not None, f"{path.name}: no leaderboard row trained from it"
        assert int(row["n_seeds"]) >= 5


def test_sweeps_are_the_shipped_leaderboard_spaces(tmp_path):
    commands = [_parsed(w) for w in _dry_run(tmp_path, "sweeps", "PG=postgresql://u@h/d")]
    spaces = {Path(a.space).name for verb, a in commands if verb == "tune"}
    shipped = {p.name for p in (ROOT / "configs" / "tune" / "leaderboard").glob("*.yaml")}
    assert spaces == shipped
    for verb, args in commands:
        if verb == "tune" and not args.report:
            header = (ROOT / args.space).read_text()
            trials = re.search(r"--n-trials (\d+)", header).group(1)
            steps = re.search(r"\s-n (\d+)", header).group(1)
            study = re.search(r"--study-name (\S+)", header).group(1)
            want = (int(trials), int(steps), study)
            assert (args.n_trials, args.n_timesteps, args.study_name) == want, args.space


def test_sweeps_without_a_database_stop_before_writing(tmp_path):
    run = subprocess.run(
        ["make", "-f", str(MK), f"OUT={tmp_path / 'out'}", "sweeps"],
        cwd=ROOT,
        capture_output=True,
        text=True,
    )
    assert run.returncode == 2
    assert "sweeps need PG=" in run.stderr and len(run.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "out").exists()


def test_recipes_are_five_seeds_each_within_the_protocols_budgets(tmp_path):
    """The student, the residual and the clone: 5 training seeds each, every env step they
    train on within the task's budget, evaluated on the protocol as one row each."""
    text = subprocess.run(
        ["make", "-n", "-f", str(MK), f"OUT={tmp_path / 'out'}", "recipes"],
        cwd=ROOT, capture_output=True, text=True, check=True,
    ).stdout  # fmt: skip
    commands = [_parsed(w) for w in _dry_run(tmp_path, "recipes")]
    by_verb: dict[str, list] = {}
    for verb, args in commands:
        by_verb.setdefault(verb, []).append(args)
    v0, v1 = PROTOCOLS["UCPR-v0"], PROTOCOLS["UCPR-Masts-v1"]
    (student,) = by_verb["oracle-student"]
    seeds = list(student.seeds)
    assert len(set(seeds)) == 5 and tuple(student.teacher_forget) == ("vibration",)
    labelled = student.episodes + student.dagger * student.dagger_episodes
    assert labelled * 500 <= v0.budget_steps  # UCPR-v0 episodes are 500 steps at its defaults
    assert np.all(np.diff(sorted(seeds)) >= labelled)  # no episode seed in two runs
    (residual,) = by_verb["train"]
    cfg = load_yaml(ROOT / residual.config)["UCPR-v0"]
    assert len(set(residual.seeds)) == 5 and cfg["residual_on"] == "cascade"
    assert cfg["n_timesteps"] <= v0.budget_steps and residual.n_timesteps is None
    expert, clone = by_verb["imitate"]
    assert expert.dagger == 0 and str(clone.expert_data).startswith(str(expert.log_folder))
    assert clone.episodes <= expert.episodes and clone.action_grid == "expert"
    loop = re.search(r"for seed in ([\d ]+); do", text).group(1).split()
    assert len(set(loop)) == 5
    assert (clone.episodes + clone.dagger * clone.dagger_episodes) * 40 <= v1.budget_steps
    names = {(a.env, a.policy_name) for a in by_verb["evaluate"]}
    assert names == {
        ("UCPR-v0", "oracle_student"),
        ("UCPR-v0", "residual_ppo"),
        ("UCPR-Masts-v1", "mast_route_clone"),
    }
    for args in by_verb["evaluate"]:
        assert args.episodes == PROTOCOLS[args.env].episodes and args.backend == "batched"
