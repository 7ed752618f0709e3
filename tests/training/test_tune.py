"""``ucpr tune``: two worker processes sharing one PostgreSQL study (a real throwaway cluster),
the embedded journal file resuming after an interruption, many-seed studies, failing trials
and bad input (one line, exit 2, nothing written)."""

from __future__ import annotations

import dataclasses
import math
import os
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

pytest.importorskip("optuna")
pytest.importorskip("stable_baselines3")

import optuna  # noqa: E402
from optuna.trial import TrialState  # noqa: E402

from tests.pg_cluster import find_binaries, pg_cluster  # noqa: E402
from ucpr_gym.cli.train import main as train_main  # noqa: E402
from ucpr_gym.cli.tune import main as tune_main  # noqa: E402
from ucpr_gym.training.tune import trial as tune_trial
from ucpr_gym.training.tune.storage import JOURNAL_NAME, driver_url  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
# A tiny PPO on 100-step episodes (control_hz 10): 32 steps per rollout, one validation episode.
BASE = """\
UCPR-v0:
  n_timesteps: 64
  policy: MlpPolicy
  n_envs: 2
  normalize: {norm_obs: true, norm_reward: true, gamma: 0.98}
  n_steps: 16
  batch_size: 32
  n_epochs: 1
  policy_kwargs: {net_arch: [8], log_std_init: -2.0}
  env_kwargs: {control_hz: 10}
"""
SPACE = """\
base: base.yaml
validation: {seed: 5000, episodes: 1, evaluations: 2}
params:
  learning_rate: {distribution: float, low: 1.0e-4, high: 1.0e-3, log: true}
  policy_kwargs.net_arch: {distribution: categorical, choices: [[8], [8, 8]]}
  env_kwargs.reward_weights.tension_smoothness: {distribution: float, low: 0.0, high: 0.2}
"""
METRICS = ("rms_error_m", "tension_ripple_n_s", "success", "episode_return")


def _space(folder: Path, params: str | None = None, extra: str = "") -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "base.yaml").write_text(BASE)
    text = SPACE if params is None else SPACE.split("params:")[0] + "params:\n" + params
    (folder / "space.yaml").write_text(extra + text)
    return folder / "space.yaml"


def _args(space: Path, runs: Path, *more: str) -> list[str]:
    return ["--env", "UCPR-v0", "--algo", "ppo", "-n", "64", "--space", str(space), "-f", str(runs),
            "--n-startup-trials", "1", *more]  # fmt: skip


def _env() -> dict[str, str]:
    return {**os.environ, "PYTHONPATH": str(ROOT), "PYTHONWARNINGS": "ignore"}


def _worker(args: list[str]) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "agents.tune", *args],
        cwd=ROOT,
        env=_env(),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def _tune(args: list[str]) -> int:
    """``ucpr tune`` in this process; argparse's own errors exit through SystemExit."""
    try:
        return tune_main(args)
    except SystemExit as exc:
        return int(exc.code)


def _one_line_error(capsys, code: int) -> str:
    err = capsys.readouterr().err
    assert code == 2, err
    assert err.count("\n") == 1 and "error:" in err and "Traceback" not in err, err
    return err


@pytest.fixture(scope="module")
def pg_url():
    if find_binaries() is None:
        pytest.skip("no PostgreSQL binaries (initdb, pg_ctl); .ci/run installs them with apt-get")
    with pg_cluster() as url:
        yield url


def _check_attrs(trials) -> None:
    for t in trials:
        assert "worker" in t.user_attrs
        if t.state == TrialState.FAIL:
            assert t.user_attrs.get("error"), t
        else:
            assert all(m in t.user_attrs for m in METRICS), t.user_attrs


def test_two_workers_share_a_postgres_study_and_the_best_config_trains(pg_url, tmp_path, capsys):
    space = _space(tmp_path / "space")
    args = ["--storage", pg_url, "--study-name", "two", "--n-trials", "4"]
    workers = [_worker(_args(space, tmp_path / f"w{k}", *args)) for k in range(2)]
    outs = [w.communicate(timeout=240) for w in workers]
    for w, (_, err) in zip(workers, outs, strict=True):
        assert w.returncode == 0, err
    study = optuna.load_study(study_name="two", storage=driver_url(pg_url))
    trials = study.get_trials()
    assert len(trials) == 4  # the study's total, not 5 per worker
    assert sorted(t.number for t in trials) == list(range(4))
    assert all(t.state.is_finished() for t in trials)
    _check_attrs(trials)
    assert any(t.state == TrialState.COMPLETE for t in trials)
    ran = [line for out, _ in outs for line in out.splitlines() if line.startswith("trial ")]
    assert sorted(int(line.split()[1]) for line in ran) == list(range(4)), outs  # once each
    # --report from a third folder reads everything from the database
    code = _tune(_args(space, tmp_path / "r", "--report", *args[:4]))
    assert code == 0, capsys.readouterr().err
    report = tmp_path / "r" / "tune" / "two" / "report"
    assert len((report / "trials.csv").read_text().splitlines()) == 5
    assert "parameter importances" in capsys.readouterr().out
    best = report / "best_config.yaml"
    train = ["--env", "UCPR-v0", "--algo", "ppo", "--config", str(best), "-n", "32"]
    code = train_main([*train, "-f", str(tmp_path / "train"), "--eval-freq", "0", "--no-progress"])
    assert code == 0, capsys.readouterr().err
    assert (tmp_path / "train" / "ppo" / "UCPR-v0_1" / "model.zip").is_file()


def test_postgres_bad_input_changes_nothing(pg_url, tmp_path, capsys):
    space = _space(tmp_path / "space")
    args = ["--storage", pg_url, "--study-name", "bad", "--n-trials", "1", "--pruner", "none"]
    assert _tune(_args(space, tmp_path / "ok", *args)) == 0
    capsys.readouterr()  # its lines and progress bar
    before = [
        (t.number, t.state, t.value)
        for t in optuna.load_study(study_name="bad", storage=driver_url(pg_url)).trials
    ]
    other = _space(tmp_path / "other", SPACE.split("params:")[1].replace("1.0e-3", "2.0e-3"))
    maximise = _space(tmp_path / "max", extra="objective: episode_return\n")
    for bad in (other, maximise):
        err = _one_line_error(capsys, _tune(_args(bad, tmp_path / "no", *args)))
        assert "exists with another" in err and "--study-name" in err
    err = _one_line_error(capsys, _tune(_args(space, tmp_path / "no", *args[:6], "-n", "32")))
    assert "n_timesteps" in err
    assert [
        (t.number, t.state, t.value)
        for t in optuna.load_study(study_name="bad", storage=driver_url(pg_url)).trials
    ] == before
    port = pg_url.rsplit(":", 1)[1].split("/")[0]
    unreachable = pg_url.replace(f":{port}/", ":1/")
    for url in (
        unreachable,
        "postgresql://",
        "postgresql://host:notaport/db",
        "mysql://a@b/c",
        "x",
    ):
        code = _tune(_args(space, tmp_path / "no", "--storage", url, "--n-trials", "1"))
        _one_line_error(capsys, code)
    assert not (tmp_path / "no").exists()


def test_embedded_study_resumes_in_the_same_file_after_an_interrupt(tmp_path, capsys, monkeypatch):
    space = _space(tmp_path / "space")
    args = _args(space, tmp_path / "runs", "--n-trials", "3", "--pruner", "none")
    journal = tmp_path / "runs" / "tune" / "ppo-UCPR-v0" / JOURNAL_NAME
    real, calls = tune_trial.run_trial, []

    def interrupted_second(trial, *a, **k):  # Ctrl-C while the second trial trains
        calls.append(trial.number)
        if len(calls) == 2:
            raise KeyboardInterrupt
        return real(trial, *a, **k)

    monkeypatch.setattr(tune_trial, "run_trial", interrupted_second)
    assert _tune(args) == 130
    assert "interrupted" in capsys.readouterr().err
    storage = optuna.storages.journal.JournalStorage(
        optuna.storages.journal.JournalFileBackend(str(journal))
    )
    first = optuna.load_study(study_name="ppo-UCPR-v0", storage=storage).get_trials()
    assert [t.state for t in first] == [TrialState.COMPLETE, TrialState.FAIL]
    assert first[1].user_attrs["error"] == "interrupted"
    monkeypatch.setattr(tune_trial, "run_trial", real)
    assert _tune(args) == 0, capsys.readouterr().err  # the same command resumes the study
    trials = optuna.load_study(study_name="ppo-UCPR-v0", storage=storage).get_trials()
    assert [t.number for t in trials] == [0, 1, 2]  # the study's total, interrupted one included
    assert trials[0].value == first[0].value and trials[0].params == first[0].params
    assert trials[2].state == TrialState.COMPLETE
    _check_attrs(trials)
    assert [p.name for p in (tmp_path / "runs" / "tune").iterdir()] == ["ppo-UCPR-v0"]


def test_seeds_run_one_config_per_training_seed(tmp_path, capsys):
    space = _space(tmp_path / "space")
    assert _tune(_args(space, tmp_path / "runs", "--seeds", "3-4", "--pruner", "none")) == 0
    out = capsys.readouterr().out
    assert "over 2 seeds" in out
    journal = tmp_path / "runs" / "tune" / "ppo-UCPR-v0-seeds" / JOURNAL_NAME
    storage = optuna.storages.journal.JournalStorage(
        optuna.storages.journal.JournalFileBackend(str(journal))
    )
    trials = optuna.load_study(study_name="ppo-UCPR-v0-seeds", storage=storage).get_trials()
    assert sorted(t.params["seed"] for t in trials) == [3, 4]
    for t in trials:  # the base config itself, trained from that seed
        cfg = (Path(t.user_attrs["run"]) / "config.yml").read_text()
        assert f"seed: {t.params['seed']}\n" in cfg and "learning_rate" not in cfg


def test_a_failing_trial_is_failed_with_its_error_and_the_study_goes_on(tmp_path, capsys):
    # an optimizer argument Adam does not take: torch refuses it when the trial builds the
    # policy (a layer of -1 units and batch_size 1, which fail there too, are now refused with
    # the space, before any study: test_tune_hostile, test_net_arch)
    params = (
        "  policy_kwargs.optimizer_kwargs: {distribution: categorical, choices: [{bogus: 1}]}\n"
    )
    space = _space(tmp_path / "space", params)
    code = _tune(_args(space, tmp_path / "runs", "--n-trials", "2"))
    out = capsys.readouterr().out
    assert code == 0
    assert out.count(" fail: ") == 2 and "no completed trial" in out, out


def test_a_diverged_trial_is_failed_and_the_study_goes_on(tmp_path, capsys, monkeypatch):
    real = tune_trial.evaluate_policies

    def nan_errors(*args, **kwargs):  # what a policy with NaN weights measures
        results, traces = real(*args, **kwargs)
        bad = [dataclasses.replace(e, rms_error_m=math.nan) for e in results[0].episodes]
        return [dataclasses.replace(results[0], episodes=tuple(bad))], traces

    monkeypatch.setattr(tune_trial, "evaluate_policies", nan_errors)
    space = _space(tmp_path / "space")
    assert _tune(_args(space, tmp_path / "runs", "--n-trials", "2", "--pruner", "none")) == 0
    out = capsys.readouterr().out
    assert out.count("fail: ValueError: diverged: validation rms_error_m is nan") == 2, out


BAD_SPACES = {
    "unknown parameter": "  learning_rat: {distribution: float, low: 0.1, high: 1.0}\n",
    "unknown distribution": "  gamma: {distribution: gaussian, low: 0.9, high: 0.99}\n",
    "bad bounds": "  gamma: {distribution: float, low: 0.99, high: 0.9}\n",
    "log": "  learning_rate: {distribution: float, low: 0.0, high: 0.1, log: true}\n",
    "unknown reward weight": "  env_kwargs.reward_weights.trackin: "
    "{distribution: float, low: 0.0, high: 1.0}\n",
    "unknown key": "  gamma: {distribution: float, low: 0.9, high: 0.99, lo: 1}\n",
    "integer": "  n_epochs: {distribution: int, low: 1.5, high: 4}\n",
}


@pytest.mark.parametrize("why", BAD_SPACES)
def test_bad_space_files_are_one_line_errors(why, tmp_path, capsys):
    space = _space(tmp_path / "space", BAD_SPACES[why])
    code = _tune(_args(space, tmp_path / "runs", "--n-trials", "1"))
    err = _one_line_error(capsys, code)
    assert str(space) in err
    assert not (tmp_path / "runs").exists()


@pytest.mark.parametrize(
    "more",
    [
        ["--n-trials", "0"],
        ["--n-trials", "-3"],
        [],  # --n-trials missing
        ["--n-trials", "2", "--seeds", "9-x"],
        ["--n-trials", "3", "--seeds", "0-1"],  # more trials than seeds
        ["--n-trials", "1", "--seeds", "4999"],  # training seeds would reach the validation seeds
        ["--n-trials", "1", "--study-name", "../x"],
        ["--n-trials", "1", "--report"],  # no such study
        *(["--n-trials", "1", "--heartbeat-interval", s] for s in ("0", "-1", "nan", "inf", "x")),
    ],
)
def test_bad_arguments_are_one_line_errors(more, tmp_path, capsys):
    space = _space(tmp_path / "space")
    code = _tune(_args(space, tmp_path / "runs", *more))
    _one_line_error(capsys, code)
    assert not (tmp_path / "runs").exists()


def test_ucpr_tune_is_registered():
    out = subprocess.run(
        [sys.executable, "-m", "ucpr_gym.cli", "tune", "--help"],
        cwd=ROOT,
        env=_env(),
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    flags = "--n-trials --storage --study-name --timeout --n-startup-trials --sampler --pruner"
    for flag in (*flags.split(), "--space", "--seeds", "--report", "--log-folder", "--heartbeat"):
        assert flag in out


@pytest.mark.parametrize(
    ("objective", "direction"),
    [
        ("rms_error_m", "minimize"),
        ("tension_ripple_n_s", "minimize"),
        ("episode_return", "maximize"),
        ("success", "maximize"),
    ],
)
def test_each_objective_has_its_direction_and_the_best_trial_is_the_best_value(
    objective, direction, tmp_path, capsys, monkeypatch
):
    """A stub trial function with known values (no training): the study optimises in the
    objective's direction, and the best trial and best_config.yaml are those of the best value."""
    from ucpr_gym.training.tune.space import OBJECTIVES

    assert OBJECTIVES[objective] == direction
    values = [0.3, 0.1, 0.2, 0.4]  # trial 1 is the lowest, trial 3 the highest

    def stub(trial, space, *args, **kwargs):
        for p in space.params:  # the trial's parameters, sampled as run_trial samples them
            p.suggest(trial)
        return values[trial.number]

    monkeypatch.setattr(tune_trial, "run_trial", stub)
    space = _space(tmp_path / "space", extra=f"objective: {objective}\n")
    args = _args(space, tmp_path / "runs", "--n-trials", "4", "--pruner", "none")
    assert _tune(args) == 0, capsys.readouterr().err
    folder = tmp_path / "runs" / "tune" / "ppo-UCPR-v0"
    storage = optuna.storages.journal.JournalStorage(
        optuna.storages.journal.JournalFileBackend(str(folder / JOURNAL_NAME))
    )
    study = optuna.load_study(study_name="ppo-UCPR-v0", storage=storage)
    assert study.direction.name.lower() == direction
    best = 1 if direction == "minimize" else 3
    assert study.best_trial.number == best
    config = (folder / "report" / "best_config.yaml").read_text()
    assert config.startswith(f"# Best trial {best} of study") and f"= {values[best]:.6g} " in config
    section = yaml.safe_load(config)["UCPR-v0"]
    params = study.trials[best].params
    assert section["learning_rate"] == params["learning_rate"]
    weight = params["env_kwargs.reward_weights.tension_smoothness"]
    assert section["env_kwargs"]["reward_weights"]["tension_smoothness"] == weight


@pytest.mark.parametrize("quiet", [False, True])
def test_each_trial_shows_its_step_bar_on_stderr_unless_no_progress(tmp_path, capsys, quiet):
    space = _space(tmp_path / "space")
    more = ["--seeds", "3", "--pruner", "none", *(["--no-progress"] if quiet else [])]
    assert _tune(_args(space, tmp_path / "runs", *more)) == 0
    out, err = capsys.readouterr()
    assert "trial 0 complete" in out and "step/s" not in out  # stdout: the trial lines only
    assert ("ppo: 100%" in err and "step/s" in err) is not quiet
