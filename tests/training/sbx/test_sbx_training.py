"""``ucpr train --framework sbx``: short runs of each SBX algorithm on the SB3 adapter, the
framework recorded and resumed within (refused across, one line), ``ucpr evaluate`` of an SBX
PPO run from the actor file it writes (no pickle), ``ucpr tune`` of an SBX algorithm, and bad
input (one line)."""

from __future__ import annotations

import io
import pickle
import shlex
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

pytest.importorskip("stable_baselines3")
pytest.importorskip("sbx", reason="SBX (the jax extra) is not installed")

import cloudpickle  # noqa: E402
import gymnasium as gym  # noqa: E402
import sbx  # noqa: E402

from tests.cli_checks import TINY_PPO  # noqa: E402
from ucpr_gym.cli import main  # noqa: E402
from ucpr_gym.training.sb3.model_policy import load_model_policy  # noqa: E402
from ucpr_gym.training.sb3.normalization import (  # noqa: E402
    observation_normalization,
    read_normalization,
)
from ucpr_gym.training.sb3.numpy_actor import ACTOR_JSON, ACTOR_NPZ, NumpyActor  # noqa: E402

OFF_POLICY = {
    "n_timesteps": 128,
    "n_envs": 2,
    "normalize": {"norm_obs": True, "norm_reward": False},
    "learning_starts": 32,
    "batch_size": 16,
    "buffer_size": 500,
    "policy_kwargs": {"net_arch": [8]},
}
TINY = {"ppo": TINY_PPO, "sac": OFF_POLICY, "tqc": OFF_POLICY, "crossq": OFF_POLICY}
CLASSES = {"ppo": sbx.PPO, "sac": sbx.SAC, "tqc": sbx.TQC, "crossq": sbx.CrossQ}


def _config(tmp_path: Path, algo: str, **extra) -> Path:
    path = tmp_path / f"{algo}.yaml"
    path.write_text(yaml.safe_dump({"UCPR-v0": {**TINY[algo], **extra}}))
    return path


def _train(tmp_path: Path, algo: str, config: Path, n: int, *more: str) -> list[str]:
    return ["train", "--env", "UCPR-v0", "--algo", algo, "--config", str(config), "-n", str(n),
            "-f", str(tmp_path / "runs"), "--eval-freq", "0", "--no-progress",
            "--env-kwargs", "speed=16", *more]  # fmt: skip


def _one_line_error(capsys, argv: list[str]) -> str:
    with pytest.raises(SystemExit) as exc:
        sys.exit(main(argv))
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip()
    assert err and "\n" not in err and "Traceback" not in err, err
    return err


@pytest.mark.parametrize("algo", ["ppo", "sac", "tqc", "crossq"])
def test_each_sbx_algorithm_trains_saves_and_loads(tmp_path, capsys, algo):
    # --framework sbx on the command line; crossq's config names the framework itself
    flag = [] if algo == "crossq" else ["--framework", "sbx"]
    config = _config(tmp_path, algo, **({"framework": "sbx"} if algo == "crossq" else {}))
    assert main(_train(tmp_path, algo, config, 300, *flag)) == 0
    run = tmp_path / "runs" / algo / "UCPR-v0_1"
    cfg = yaml.safe_load((run / "config.yml").read_text())
    assert cfg["framework"] == "sbx" and cfg["algo"] == algo
    assert cfg["n_timesteps_trained"] >= 300
    model = CLASSES[algo].load(str(run / "model.zip"))
    assert model.num_timesteps == cfg["n_timesteps_trained"]
    assert (run / "vecnormalize.npz").is_file()
    # the actor file where it expresses the actor (CrossQ's batch renorm it does not)
    assert (run / ACTOR_JSON).is_file() == (algo != "crossq")
    assert str(run) in capsys.readouterr().out


def test_sbx_resume_continues_and_cross_framework_resume_is_refused(tmp_path, capsys, monkeypatch):
    config = _config(tmp_path, "ppo")
    assert main(_train(tmp_path, "ppo", config, 128, "--framework", "sbx")) == 0
    first = tmp_path / "runs" / "ppo" / "UCPR-v0_1"
    more = ["--framework", "sbx", "--resume", str(first)]
    # an SBX zip keeps its weights in a pickle: resumed only when the user trusts it
    err = _one_line_error(capsys, _train(tmp_path, "ppo", config, 128, *more))
    assert "UCPR_TRUST_MODEL_PICKLES=1" in err and str(first / "model.zip") in err
    monkeypatch.setenv("UCPR_TRUST_MODEL_PICKLES", "1")
    assert main(_train(tmp_path, "ppo", config, 128, *more)) == 0
    second = tmp_path / "runs" / "ppo" / "UCPR-v0_2"
    cfg = yaml.safe_load((second / "config.yml").read_text())
    assert cfg["framework"] == "sbx" and cfg["resumed_from"] == str(first / "model.zip")
    assert sbx.PPO.load(str(second / "model.zip")).num_timesteps == 256  # 128 + 128 more
    capsys.readouterr()
    # an sbx run resumed with sb3 (the default), and an sb3 run resumed with sbx
    err = _one_line_error(capsys, _train(tmp_path, "ppo", config, 128, "--resume", str(first)))
    assert "is a sbx run, not sb3" in err and "--framework sbx" in err
    assert main(_train(tmp_path, "ppo", config, 128)) == 0
    sb3_run = tmp_path / "runs" / "ppo" / "UCPR-v0_3"
    assert yaml.safe_load((sb3_run / "config.yml").read_text())["framework"] == "sb3"
    capsys.readouterr()
    more = ["--framework", "sbx", "--resume", str(sb3_run)]
    err = _one_line_error(capsys, _train(tmp_path, "ppo", config, 128, *more))
    assert "is a sb3 run, not sbx" in err
    assert sorted(p.name for p in (tmp_path / "runs" / "ppo").iterdir()) == [
        "UCPR-v0_1",
        "UCPR-v0_2",
        "UCPR-v0_3",
    ]  # the refused resumes made no folder


def test_ucpr_evaluate_runs_an_sbx_ppo_run_from_its_actor_file(tmp_path, capsys, monkeypatch):
    """The run writes its actor file, so evaluate needs no trust variable and no pickle, and
    acts as SBX's predict (to float32 rounding)."""
    assert main(_train(tmp_path, "ppo", _config(tmp_path, "ppo"), 128, "--framework", "sbx")) == 0
    run = tmp_path / "runs" / "ppo" / "UCPR-v0_1"
    assert (run / ACTOR_JSON).is_file() and (run / ACTOR_NPZ).is_file()
    env = gym.make("UCPR-v0", speed=16)
    model = sbx.PPO.load(str(run / "model.zip"))  # the reference: SBX's own (pickled) load
    norm = observation_normalization(read_normalization(run))
    capsys.readouterr()

    def refuse(*args, **kwargs):
        raise AssertionError("unpickled something")

    monkeypatch.delenv("UCPR_TRUST_MODEL_PICKLES", raising=False)
    monkeypatch.setattr(cloudpickle, "loads", refuse)
    monkeypatch.setattr(pickle, "loads", refuse)
    policy, cfg = load_model_policy(run, env)
    assert policy.model is None and isinstance(policy.actor, NumpyActor)
    assert cfg["framework"] == "sbx"
    rng = np.random.default_rng(0)
    obs, info = env.reset(seed=10_000)
    for o in [obs, *rng.normal(0.0, 3.0, (50, *obs.shape)).astype(np.float32)]:
        np.testing.assert_array_equal(policy.normalize(o), norm(o))
        want = model.predict(norm(o), deterministic=True)[0]
        np.testing.assert_allclose(policy.act(o, info), want, rtol=0, atol=1e-5)
    out = tmp_path / "eval"
    argv = ["evaluate", "--env", "UCPR-v0", "--model", str(run), "--baselines", "zero"]
    assert main([*argv, "--episodes", "1", "--out", str(out)]) == 0
    table = (out / "results.md").read_text()
    assert "| zero | 1 |" in table and "ppo:UCPR-v0_1" in table


def test_an_sbx_zip_without_its_actor_file_still_needs_the_trust_variable(
    tmp_path, capsys, monkeypatch
):
    """The model.zip itself (here: a run folder whose actor file was removed, and the zip
    named directly) is still refused in one line without ``UCPR_TRUST_MODEL_PICKLES=1``."""
    monkeypatch.delenv("UCPR_TRUST_MODEL_PICKLES", raising=False)
    assert main(_train(tmp_path, "ppo", _config(tmp_path, "ppo"), 128, "--framework", "sbx")) == 0
    run = tmp_path / "runs" / "ppo" / "UCPR-v0_1"
    capsys.readouterr()
    argv = ["evaluate", "--env", "UCPR-v0", "--baselines", "zero", "--episodes", "1"]
    no = str(tmp_path / "no")
    err = _one_line_error(capsys, [*argv, "--model", str(run / "model.zip"), "--out", no])
    assert "UCPR_TRUST_MODEL_PICKLES=1" in err and str(run / "model.zip") in err
    (run / ACTOR_JSON).unlink()
    err = _one_line_error(capsys, [*argv, "--model", str(run), "--out", no])
    assert "UCPR_TRUST_MODEL_PICKLES=1" in err and not (tmp_path / "no").exists()


def test_export_actors_rewrites_an_sbx_run_s_actor_file_when_trusted(tmp_path, capsys, monkeypatch):
    """``scripts/export_actors.py --run`` on an SBX PPO run: refused in one line without the
    trust variable (nothing written), with it the actor file the training wrote."""
    from tests.test_ucpr_experiments import _script

    assert main(_train(tmp_path, "ppo", _config(tmp_path, "ppo"), 128, "--framework", "sbx")) == 0
    run = tmp_path / "runs" / "ppo" / "UCPR-v0_1"
    written = {f: (run / f).read_bytes() for f in (ACTOR_JSON, ACTOR_NPZ)}
    for f in written:
        (run / f).unlink()
    capsys.readouterr()
    monkeypatch.delenv("UCPR_TRUST_MODEL_PICKLES", raising=False)
    assert _script("export_actors").main(["--run", str(run)]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "UCPR_TRUST_MODEL_PICKLES=1" in err
    assert not (run / ACTOR_JSON).exists() and not (run / ACTOR_NPZ).exists()
    monkeypatch.setenv("UCPR_TRUST_MODEL_PICKLES", "1")
    assert _script("export_actors").main(["--run", str(run)]) == 0
    assert (run / ACTOR_JSON).read_bytes() == written[ACTOR_JSON]
    with np.load(run / ACTOR_NPZ) as a, np.load(io.BytesIO(written[ACTOR_NPZ])) as b:
        assert a.files == b.files and all(np.array_equal(a[k], b[k]) for k in a.files)


def test_export_actors_refuses_an_sbx_crossq_run_in_one_line(tmp_path, capsys, monkeypatch):
    """CrossQ's batch-renormalised actor is no actor file: one line, nothing written."""
    from tests.test_ucpr_experiments import _script

    run = tmp_path / "crossq_run"
    run.mkdir()
    sbx.CrossQ("MlpPolicy", gym.make("Pendulum-v1"), seed=0, buffer_size=10).save(run / "model.zip")
    (run / "config.yml").write_text("env: Pendulum-v1\nalgo: crossq\nframework: sbx\n")
    monkeypatch.setenv("UCPR_TRUST_MODEL_PICKLES", "1")
    assert _script("export_actors").main(["--run", str(run)]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "CrossQPolicy" in err and "keeps its model.zip" in err
    assert sorted(p.name for p in run.iterdir()) == ["config.yml", "model.zip"]


@pytest.mark.parametrize(
    ("more", "expected"),
    [
        (["--framework", "jax"], "invalid choice: 'jax'"),
        (["--algo", "td3", "--framework", "sbx"], "--algo td3 is not in --framework sbx"),
        (["--algo", "crossq"], "--algo crossq is not in --framework sb3"),
    ],
)
def test_bad_framework_or_algorithm_is_one_line(tmp_path, capsys, more, expected):
    argv = _train(tmp_path, "ppo", _config(tmp_path, "ppo"), 128)
    if "--algo" in more:
        argv[argv.index("--algo") + 1 : argv.index("--algo") + 2] = [more[1]]
        more = more[2:]
    assert expected in _one_line_error(capsys, [*argv, *more])
    assert not (tmp_path / "runs").exists()


def test_a_bad_framework_in_the_config_is_one_line(tmp_path, capsys):
    config = _config(tmp_path, "ppo", framework="jax")
    err = _one_line_error(capsys, _train(tmp_path, "ppo", config, 128))
    assert "framework 'jax'" in err and str(config) in err


def test_ucpr_tune_sweeps_an_sbx_algorithm(tmp_path, capsys):
    pytest.importorskip("optuna")
    from ucpr_gym.cli.tune import main as tune_main

    base = {**TINY_PPO, "framework": "sbx", "env_kwargs": {"control_hz": 10}, "n_steps": 16}
    base["batch_size"] = 32
    (tmp_path / "base.yaml").write_text(yaml.safe_dump({"UCPR-v0": base}))
    (tmp_path / "space.yaml").write_text(
        "base: base.yaml\nvalidation: {seed: 5000, episodes: 1, evaluations: 1}\nparams:\n"
        "  learning_rate: {distribution: float, low: 1.0e-4, high: 1.0e-3, log: true}\n"
    )
    runs, space = tmp_path / "runs", str(tmp_path / "space.yaml")
    args = ["--env", "UCPR-v0", "--algo", "ppo", "-n", "64", "--space", space, "-f", str(runs),
            "--n-trials", "2", "--n-startup-trials", "1"]  # fmt: skip
    assert tune_main(args) == 0, capsys.readouterr().err
    configs = sorted((runs / "tune").glob("*/trials/trial_*/ppo/UCPR-v0_1/config.yml"))
    assert len(configs) == 2, shlex.join(str(p) for p in (runs / "tune").rglob("*"))
    assert all(yaml.safe_load(c.read_text())["framework"] == "sbx" for c in configs)


@pytest.mark.parametrize("missing", ["jax", "sbx"])
def test_without_the_jax_extra_one_line_and_exit_2(tmp_path, capsys, monkeypatch, missing):
    monkeypatch.setitem(sys.modules, missing, None)  # import fails
    argv = _train(tmp_path, "ppo", _config(tmp_path, "ppo"), 128, "--framework", "sbx")
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith("ucpr train: error:")
    assert f"needs {missing}" in err and "sbx-rl" in err and "jax[cpu]" in err
    assert not (tmp_path / "runs").exists()
