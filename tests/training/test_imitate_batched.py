"""``ucpr imitate --backend batched``: the expert's and the DAgger rounds' episodes on the env
id's native vector env equal those of the PyBullet env, seed by seed."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
import yaml

import ucpr_gym  # noqa: F401
from tests.training.test_imitate import TINY_PPO
from ucpr_gym.baselines import scripted_baselines
from ucpr_gym.cli import imitate as cli
from ucpr_gym.training.imitation.distil import imitate, layout_options
from ucpr_gym.training.imitation.rollouts import collect, load_rollouts

V1 = "UCPR-Masts-v1"


def _expert(env, name):
    return next(b for b in scripted_baselines(env) if b.name == name)


def _both(env_id, name, kwargs, seeds, num_envs, layouts=None, driver=None):
    env = gym.make(env_id, max_episode_steps=-1, **kwargs)
    venv = gym.make_vec(
        env_id,
        num_envs=num_envs,
        vectorization_mode="vector_entry_point",
        max_episode_steps=-1,
        **kwargs,
    )
    try:
        options = layout_options(env, layouts, seeds) if layouts else None
        single = collect(env, _expert(env, name), seeds, driver=driver, options=options)
        batched = collect(venv, _expert(venv, name), seeds, driver=driver, options=options)
    finally:
        env.close()
        venv.close()
    return single, batched


def _assert_same(single, batched):
    assert np.array_equal(single.episode, batched.episode)  # the same episode lengths
    np.testing.assert_allclose(batched.obs, single.obs, rtol=0, atol=1e-5)
    np.testing.assert_allclose(batched.expert_action, single.expert_action, rtol=0, atol=1e-5)
    np.testing.assert_allclose(batched.reward, single.reward, rtol=1e-5, atol=1e-9)
    np.testing.assert_allclose(batched.returns, single.returns, rtol=1e-5)
    assert batched.successes == single.successes


def _tanh_driver(obs):  # a deterministic stand-in for the clone (one observation or a batch)
    return np.tanh(obs[..., :6] - obs[..., 6:12]).astype(np.float32)


@pytest.mark.parametrize("driver", [None, _tanh_driver], ids=["expert", "driver"])
def test_mast_route_on_the_batched_backend_equals_the_pybullet_env(driver):
    """5 episodes on 3 sub-envs (two take a second episode, one runs on unrecorded) on the
    layouts of ``--layouts 0-2`` (each reset with its own bank index)."""
    single, batched = _both(V1, "mast_route", {}, list(range(5)), 3, (0, 2), driver)
    _assert_same(single, batched)
    assert len(single.returns) == 5 and np.ptp(single.expert_action, axis=0).max() > 0.1
    if driver is None:  # the expert completes the loops (40 decisions each) ...
        assert len(single.obs) == 5 * 40 and sum(single.successes) >= 4
    else:  # ... the driver's episodes end early: the terminations are compared too
        assert np.bincount(single.episode).max() < 40


def test_fewer_episodes_than_sub_envs_and_the_tracking_controllers():
    single, batched = _both(
        "UCPR-v0", "calibrating_cascade", {"speed": 16.0}, [4, 9], 4, driver=None
    )
    _assert_same(single, batched)
    assert len(batched.returns) == 2


@pytest.mark.slow
def test_mast_planner_of_masts_v0_on_the_batched_backend():
    single, batched = _both("UCPR-Masts-v0", "mast_planner", {}, [0, 1, 2], 2)
    _assert_same(single, batched)


@pytest.fixture
def tiny_config(tmp_path):
    path = tmp_path / "ppo.yaml"
    path.write_text(yaml.safe_dump({V1: TINY_PPO["UCPR-v0"]}))
    return path


@pytest.mark.parametrize(
    ("sizes", "num_envs"),
    [
        (["3", "2", "2", "--layouts", "0-1"], 2),
        # the shipped config: a forward pass over a batch rounds differently (1e-7), which
        # moved where the clone's failing episodes of the DAgger round ended (2048 samples
        # batched, 2054 on PyBullet), before the driver took the rows one by one
        pytest.param(["40", "20", "5"], 32, marks=pytest.mark.slow),
    ],
    ids=["tiny", "shipped-config"],
)
def test_imitate_on_both_backends_writes_the_same_run(tmp_path, tiny_config, sizes, num_envs):
    """End to end: ``ucpr imitate --env UCPR-Masts-v1`` (batched by default) and
    ``--backend pybullet`` collect the same expert episodes and the same DAgger round."""
    runs = {}
    config = ["--config", str(tiny_config)] if num_envs == 2 else []
    for backend in ("batched", "pybullet"):
        argv = ["--env", V1, *config, "--episodes", sizes[0], "--dagger", "1"]
        argv += ["--dagger-episodes", sizes[1], "--epochs", sizes[2], *sizes[3:]]
        argv += ["--no-progress", "-f", str(tmp_path / backend)]
        argv += ["--num-envs", "2"] if num_envs == 2 else []
        argv += [] if backend == "batched" else ["--backend", "pybullet"]
        assert cli.main(argv) == 0
        (runs[backend],) = (tmp_path / backend / "bc").iterdir()
    cfg = {b: yaml.safe_load((r / "config.yml").read_text()) for b, r in runs.items()}
    assert cfg["batched"]["backend"] == "batched" and cfg["pybullet"]["backend"] == "pybullet"
    assert cfg["batched"]["num_envs"] == num_envs and cfg["pybullet"]["num_envs"] is None
    data = {b: load_rollouts(r / "expert_rollouts.npz")[0] for b, r in runs.items()}
    _assert_same(data["pybullet"], data["batched"])
    rows = {b: (r / "imitation.csv").read_text().splitlines() for b, r in runs.items()}
    assert len(rows["batched"]) == 3  # header, the expert's round, one DAgger round
    assert rows["batched"][0] == rows["pybullet"][0]
    for batched, pybullet in zip(rows["batched"][1:], rows["pybullet"][1:], strict=True):
        # round, driver, episodes, samples; then the fits and the returns of the same samples
        assert batched.split(",")[:4] == pybullet.split(",")[:4]
        numbers = [[float(v) for v in row.split(",")[4:]] for row in (batched, pybullet)]
        np.testing.assert_allclose(*numbers, rtol=1e-6)


def test_the_default_backend_is_batched_unless_the_expert_reads_one_env(tmp_path):
    path = tmp_path / "ppo.yaml"
    path.write_text(yaml.safe_dump(TINY_PPO))
    backends = {}
    for expert in ("oracle", "integral"):
        run = imitate(
            "UCPR-v0",
            expert,
            path,
            episodes=1,
            dagger_rounds=0,
            epochs=1,
            log_folder=tmp_path / expert,
            env_kwargs={"speed": 16.0},
            verbose=0,
        )
        backends[expert] = yaml.safe_load((run / "config.yml").read_text())["backend"]
    assert backends == {"oracle": "pybullet", "integral": "batched"}
