"""Model files carry no code: a ``model.zip`` loads with nothing unpickled from it (a crafted
payload never runs), and the shipped agents' actor files are read with no pickle at all."""

from __future__ import annotations

import base64
import json
import os
import pickle
import shutil
import zipfile
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

import cloudpickle  # noqa: E402
import torch  # noqa: E402
from stable_baselines3 import PPO  # noqa: E402

import ucpr_gym  # noqa: E402, F401  (registers the envs)
from ucpr_gym.errors import CliError  # noqa: E402
from ucpr_gym.evaluation import pretrained as pt  # noqa: E402
from ucpr_gym.training.sb3.model_policy import load_model_policy  # noqa: E402
from ucpr_gym.training.sb3.model_zip import load_model  # noqa: E402
from ucpr_gym.training.sb3.numpy_actor import ACTOR_JSON, ACTOR_NPZ, load_actor  # noqa: E402

REPO = Path(__file__).resolve().parents[2]


class _Payload:
    """Unpickling it creates ``marker`` (what a hostile zip would do with any call)."""

    def __init__(self, marker: Path):
        self.marker = str(marker)

    def __reduce__(self):
        return (os.mkdir, (self.marker,))


def _serialized(obj) -> dict:
    return {
        ":type:": "<class 'x'>",
        ":serialized:": base64.b64encode(cloudpickle.dumps(obj)).decode(),
    }


def _crafted(src: Path, out: Path, **entries) -> Path:
    """A copy of the model.zip ``src`` with ``data`` entries added or their pickle replaced."""
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(out, "w") as zout:
        for item in zin.namelist():
            raw = zin.read(item)
            if item == "data":
                data = json.loads(raw)
                for key, value in entries.items():
                    # an entry the zip has keeps its readable fields, its pickle replaced
                    serialized = isinstance(data.get(key), dict)
                    data[key] = (
                        {**data[key], ":serialized:": value[":serialized:"]}
                        if serialized
                        else value
                    )
                raw = json.dumps(data).encode()
            zout.writestr(item, raw)
    return out


@pytest.fixture(scope="module")
def ucpr_run(tmp_path_factory) -> Path:
    """A run folder of an (untrained) PPO on UCPR-v0, as ``ucpr train`` lays it out."""
    folder = tmp_path_factory.mktemp("run") / "UCPR-v0_1"
    folder.mkdir()
    env = gym.make("UCPR-v0")
    PPO("MlpPolicy", env, n_steps=64, batch_size=64, seed=0, device="cpu").save(
        folder / "model.zip"
    )
    (folder / "config.yml").write_text("env: UCPR-v0\nalgo: ppo\nhyperparams: {}\n")
    env.close()
    return folder


def test_the_payload_runs_under_plain_sb3_load(ucpr_run, tmp_path):
    """The crafted file is live: SB3's own load runs it (what ``ucpr evaluate`` did before)."""
    marker = tmp_path / "pwned"
    bad = _crafted(
        ucpr_run / "model.zip", tmp_path / "m.zip", observation_space=_serialized(_Payload(marker))
    )
    with pytest.raises(Exception):  # noqa: B017 - the payload's None is not a space
        PPO.load(bad, device="cpu")
    assert marker.exists()


@pytest.mark.parametrize(
    "key", ["observation_space", "policy_class", "learning_rate", "ep_info_buffer"]
)
def test_a_payload_in_a_rebuilt_entry_never_runs(ucpr_run, tmp_path, key, capsys):
    marker = tmp_path / "pwned"
    run = tmp_path / "run"
    shutil.copytree(ucpr_run, run)
    _crafted(ucpr_run / "model.zip", run / "model.zip", **{key: _serialized(_Payload(marker))})
    from ucpr_gym.cli.evaluate import main

    argv = ["--env", "UCPR-v0", "--model", str(run), "--baselines", "none", "--episodes", "1"]
    code = main([*argv, "--out", str(tmp_path / "eval")])
    assert code == 0, capsys.readouterr().err  # rebuilt from its readable fields or config
    assert not marker.exists()


def test_a_payload_in_an_unknown_entry_is_refused_in_one_line(ucpr_run, tmp_path, capsys):
    marker = tmp_path / "pwned"
    run = tmp_path / "run"
    shutil.copytree(ucpr_run, run)
    _crafted(ucpr_run / "model.zip", run / "model.zip", evil=_serialized(_Payload(marker)))
    from ucpr_gym.cli.evaluate import main

    argv = ["--env", "UCPR-v0", "--model", str(run), "--baselines", "none", "--episodes", "1"]
    assert main([*argv, "--out", str(tmp_path / "eval")]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "'evil'" in err and str(run / "model.zip") in err
    assert not marker.exists() and not (tmp_path / "eval").exists()


def test_resume_never_runs_a_payload(ucpr_run, tmp_path, capsys):
    """``ucpr train --resume`` rebuilds the schedules from the run's config.yml and trains on;
    an entry it cannot rebuild is refused before any run folder exists."""
    from ucpr_gym.cli.train import main

    marker = tmp_path / "pwned"
    payload = _serialized(_Payload(marker))
    run = tmp_path / "run"
    shutil.copytree(ucpr_run, run)
    _crafted(
        ucpr_run / "model.zip", run / "model.zip", learning_rate=payload, ep_info_buffer=payload
    )
    argv = ["--env", "UCPR-v0", "--algo", "ppo", "--resume", str(run), "-n", "64", "--n-envs", "1"]
    argv += ["--eval-freq", "0", "--no-progress", "-f", str(tmp_path / "runs")]
    argv += ["--config", str(REPO / "configs/agents/ppo_ucpr.yaml")]
    assert main(argv) == 0, capsys.readouterr().err
    assert not marker.exists()
    _crafted(ucpr_run / "model.zip", run / "model.zip", evil=payload)
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and err.count("--resume") == 1 and "'evil'" in err
    assert not marker.exists() and not (tmp_path / "runs" / "ppo" / "UCPR-v0_2").exists()


def test_resume_needs_the_config_for_a_schedule(ucpr_run, tmp_path):
    """Without the run's config.yml a schedule cannot be rebuilt: refused for training (the
    run would train on another learning rate), never unpickled."""
    zip_path = _crafted(
        ucpr_run / "model.zip", tmp_path / "model.zip", learning_rate=_serialized(1e-3)
    )
    with pytest.raises(CliError, match="learning_rate needs the run's config.yml"):
        load_model(PPO, zip_path, training=True)
    assert load_model(PPO, zip_path).learning_rate == PPO.__init__.__defaults__[0]  # evaluation


@pytest.mark.parametrize("name", pt.list_pretrained())
def test_shipped_zips_load_with_nothing_unpickled(name, monkeypatch):
    """Every shipped model.zip loads with cloudpickle and pickle switched off, and equals SB3's
    own load (weights, spaces, policy kwargs, schedules)."""
    folder = pt.pretrained_dir(name)
    reference = PPO.load(folder / "model.zip", device="cpu")

    def refuse(*args, **kwargs):
        raise AssertionError("unpickled")

    monkeypatch.setattr(cloudpickle, "loads", refuse)
    monkeypatch.setattr(pickle, "loads", refuse)
    hyper = pt.read_run_config(folder / "config.yml")["hyperparams"]
    model = load_model(PPO, folder / "model.zip", hyperparams=hyper, training=True)
    want, got = reference.policy.state_dict(), model.policy.state_dict()
    assert want.keys() == got.keys() and all(torch.equal(want[k], got[k]) for k in want)
    assert model.observation_space == reference.observation_space
    assert model.action_space == reference.action_space
    assert model.policy_kwargs == reference.policy_kwargs
    for progress in (1.0, 0.5, 0.0):
        assert model.lr_schedule(progress) == reference.lr_schedule(progress)
        assert model.clip_range(progress) == reference.clip_range(progress)


@pytest.mark.parametrize("name", pt.list_pretrained())
def test_shipped_actor_file_is_the_export_of_its_zip(name, tmp_path):
    """``scripts/export_actors.py`` rebuilds the shipped actor file from the model.zip, and
    the actor file acts as the model.zip does (same numpy function, same normalisation)."""
    folder = tmp_path / name
    shutil.copytree(pt.pretrained_dir(name), folder)
    for f in (ACTOR_JSON, ACTOR_NPZ):
        (folder / f).unlink()
    from tests.test_ucpr_experiments import _script

    assert _script("export_actors").main(["--run", str(folder)]) == 0
    shipped = pt.pretrained_dir(name)
    assert json.loads((folder / ACTOR_JSON).read_text()) == json.loads(
        (shipped / ACTOR_JSON).read_text()
    )
    with np.load(folder / ACTOR_NPZ) as a, np.load(shipped / ACTOR_NPZ) as b:
        assert a.files == b.files and all(np.array_equal(a[k], b[k]) for k in a.files)

    env = gym.make(pt.read_run_config(shipped / "config.yml")["env"])
    from_actor, _ = load_model_policy(f"pretrained:{name}", env)
    from_zip, _ = load_model_policy(shipped / "model.zip", env)
    assert from_actor.model is None and from_zip.model is not None
    rng = np.random.default_rng(0)
    shape = from_actor.actor.weights[0].shape[1:]
    for _ in range(20):
        z = rng.normal(0.0, 3.0, shape).astype(np.float32)
        np.testing.assert_array_equal(from_actor.actor(z), from_zip.actor(z))
    obs = rng.normal(0.0, 1.0, shape).astype(np.float32)  # (frames stacked)
    np.testing.assert_array_equal(from_actor.normalize(obs), from_zip.normalize(obs))
    env.close()


def _actor_folder(tmp_path: Path) -> Path:
    folder = tmp_path / "actor"
    shutil.copytree(pt.pretrained_dir("UCPR-v0-demo"), folder)
    return folder


@pytest.mark.parametrize(
    ("edit", "match"),
    [
        (lambda c, a: c.update(activation="elu"), "activation must be one of"),
        (lambda c, a: c.update(version=3), "version 1 or 2"),
        (lambda c, a: c.update(version=2), "version 2 needs squash"),
        (lambda c, a: c.update(squash="tanh"), "squash needs version 2"),
        (lambda c, a: c.update(version=2, squash="sigmoid"), "squash must be null or 'tanh'"),
        (
            lambda c, a: c.update(
                version=2, squash="tanh", action={**c["action"], "low": ["-inf"] * 3}
            ),
            "squash 'tanh' needs finite action bounds",
        ),
        (lambda c, a: c["observation"].update(shape=[27]), "observation.low must be 27"),
        (lambda c, a: c["action"]["low"].__setitem__(0, "nan"), "action.low must be 3 numbers"),
        (lambda c, a: c.update(normalization={"clip_obs": -1, "epsilon": 1e-8}), "normalization"),
        (lambda c, a: a.__setitem__("weight_1", a["weight_1"][:, :-1]), "weight_1/bias_1 must be"),
        (lambda c, a: a.__setitem__("bias_2", a["bias_2"].astype(np.float64)), "weight_2/bias_2"),
        (lambda c, a: a.pop("obs_var"), "missing \\['obs_var'\\]"),
        (lambda c, a: a.__setitem__("obs_var", -a["obs_var"]), "var >= 0"),
        (lambda c, a: a.__setitem__("obs_mean", np.array([{"x": 1}] * 26)), "allow_pickle=False"),
    ],
)
def test_a_bad_actor_file_is_refused_in_one_line(tmp_path, edit, match):
    folder = _actor_folder(tmp_path)
    config = json.loads((folder / ACTOR_JSON).read_text())
    with np.load(folder / ACTOR_NPZ) as z:
        arrays = {k: z[k] for k in z.files}
    edit(config, arrays)
    (folder / ACTOR_JSON).write_text(json.dumps(config))
    np.savez(folder / ACTOR_NPZ, **arrays)
    with pytest.raises(CliError, match=match) as exc:
        load_actor(folder)
    assert "\n" not in str(exc.value)


def test_actor_file_oversized_or_not_json_is_refused(tmp_path):
    folder = _actor_folder(tmp_path)
    (folder / ACTOR_JSON).write_bytes(b"{" * 2_000_000)
    with pytest.raises(CliError, match="larger than 1000000 bytes"):
        load_actor(folder)
    (folder / ACTOR_JSON).write_bytes(b"\xff\xfe")
    with pytest.raises(CliError, match="not an actor file"):
        load_actor(folder)
