"""agents.imitate: behaviour cloning + DAgger into an ordinary PPO run folder."""

from __future__ import annotations

import numpy as np
import pytest
import yaml

from agents import evaluate as ev
from agents import imitate as im
from agents import train as tr
from agents.common import make_env_fn
from ucpr_gym.baselines import FeedbackController, ZeroCorrection, scripted_baselines
from ucpr_gym.cli.command import CliError
from ucpr_gym.evaluation.loop import run_episode

FAST_ENV = {"speed": 16.0}  # 250-step episodes
TINY_PPO = {
    "UCPR-v0": {
        "n_timesteps": 128,
        "policy": "MlpPolicy",
        "n_envs": 1,
        "normalize": {"norm_obs": True, "norm_reward": True},
        "n_steps": 64,
        "batch_size": 64,
        "n_epochs": 1,
        "policy_kwargs": {"net_arch": [32, 32], "activation_fn": "tanh", "log_std_init": -2.0},
    }
}


@pytest.fixture
def tiny_config(tmp_path):
    path = tmp_path / "ppo.yaml"
    path.write_text(yaml.safe_dump(TINY_PPO))
    return path


def test_fit_actor_learns_a_linear_expert_and_leaves_the_critic(tiny_config):
    import torch
    from stable_baselines3 import PPO

    env = make_env_fn("UCPR-v0", FAST_ENV)
    model = PPO(
        "MlpPolicy", env, seed=0, policy_kwargs={"net_arch": [32, 32], "log_std_init": -2.0}
    )
    rng = np.random.default_rng(0)
    obs = rng.normal(size=(3000, env.observation_space.shape[0])).astype(np.float32)
    w = rng.normal(scale=0.2, size=(env.observation_space.shape[0], 3))
    target = np.clip(obs @ w, -1, 1).astype(np.float32)
    critic = {
        k: v.clone() for k, v in model.policy.state_dict().items() if "value" in k or k == "log_std"
    }
    with torch.no_grad():
        before = float(
            (
                (
                    model.policy.get_distribution(torch.as_tensor(obs[:500])).distribution.mean
                    - torch.as_tensor(target[:500])
                )
                ** 2
            ).mean()
        )
    train, val = im.fit_actor(
        model.policy, obs[500:], target[500:], epochs=40, val_obs=obs[:500], val_target=target[:500]
    )
    assert val < 0.1 * before and val < 0.02 and train < 0.02
    after = model.policy.state_dict()
    for k, v in critic.items():
        assert torch.equal(after[k], v), k
    env.close()


def test_fit_critic_learns_returns_and_leaves_the_actor():
    import torch
    from stable_baselines3 import PPO

    env = make_env_fn("UCPR-v0", FAST_ENV)
    model = PPO("MlpPolicy", env, seed=0, policy_kwargs={"net_arch": [32, 32]})
    rng = np.random.default_rng(1)
    obs = rng.normal(size=(3000, env.observation_space.shape[0])).astype(np.float32)
    target = 2.0 * np.tanh(obs[:, 0] - 0.5 * obs[:, 3]) - 1.0
    actor = {k: v.clone() for k, v in model.policy.state_dict().items() if "value" not in k}
    mse = im.fit_critic(model.policy, obs, target, epochs=30)
    assert mse < 0.1 * float(np.var(target))  # an untrained critic: ≈ var + mean²
    after = model.policy.state_dict()
    for k, v in actor.items():
        assert torch.equal(after[k], v), k
    env.close()


def test_discounted_and_reward_statistics_match_vecnormalize():
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    reward = np.array([1.0, 1.0, 1.0, 2.0, -1.0])
    episode = np.array([0, 0, 0, 1, 1])
    np.testing.assert_allclose(im.discounted(reward, episode, 0.5), [1.75, 1.5, 1.0, 1.5, -1.0])
    venv = DummyVecEnv([lambda: make_env_fn("UCPR-v0", FAST_ENV)])
    mine, ref = VecNormalize(venv, gamma=0.9), VecNormalize(venv, gamma=0.9)
    im.reward_statistics(mine, reward, episode)
    for t, r in enumerate(reward):  # what VecNormalize.step_wait does, step by step
        if t > 0 and episode[t] != episode[t - 1]:
            ref.returns[:] = 0
        ref._update_reward(np.array([r]))
    assert mine.ret_rms.var == pytest.approx(ref.ret_rms.var)
    assert mine.ret_rms.mean == pytest.approx(ref.ret_rms.mean)
    venv.close()


def test_collect_steps_with_the_driver_and_labels_with_the_expert():
    env = make_env_fn("UCPR-v0", FAST_ENV)
    expert = FeedbackController.for_env(env)
    data = im.collect(env, expert, [5], driver=lambda obs: np.zeros(3, np.float32))
    zero = run_episode(env, ZeroCorrection(), 5)
    # The episode is the zero controller's (the driver stepped it) ...
    assert data.returns[0] == pytest.approx(zero.episode_return)
    # ... but the labels are the integrator's answers to those states, not zeros.
    assert np.abs(data.expert_action).max() > 0.1
    assert len(data.obs) == len(data.expert_action) == len(data.episode) == zero.steps
    env.close()


def test_imitate_writes_a_ppo_run_that_evaluates_and_fine_tunes(tmp_path, tiny_config):
    import torch

    torch.set_num_threads(2)
    run = im.imitate(
        "UCPR-v0",
        "integral",
        tiny_config,
        episodes=2,
        dagger_rounds=1,
        dagger_episodes=1,
        epochs=3,
        log_folder=tmp_path / "runs",
        env_kwargs=FAST_ENV,
        verbose=0,
    )
    assert run == tmp_path / "runs" / "bc" / "UCPR-v0_1"
    # one torch thread, as ucpr train: two on two busy cores made the clone's fits ~6x slower
    assert torch.get_num_threads() == 1
    for name in ("model.zip", "vecnormalize.pkl", "config.yml", "command.txt", "imitation.csv"):
        assert (run / name).is_file(), name
    cfg = yaml.safe_load((run / "config.yml").read_text())
    assert cfg["algo"] == "ppo" and cfg["expert"] == "integral" and cfg["seeds"] == [0, 2]
    rows = (run / "imitation.csv").read_text().splitlines()
    assert rows[0].startswith("round,driver") and len(rows) == 3
    # as ucpr train's runs, for the leaderboard's steps and wall-time columns: every labelled
    # step of the 3 episodes (at most 250 each: this expert ends some early) and the seconds
    samples = int(rows[-1].split(",")[rows[0].split(",").index("samples")])
    assert cfg["n_timesteps_trained"] == samples and 0 < samples <= 3 * 250
    assert 0 < cfg["wall_time_s"] < 600
    env = make_env_fn("UCPR-v0", FAST_ENV)
    policy, _ = ev.load_model_policy(run, env)
    assert policy.name == "bc:UCPR-v0_1"
    obs, _ = env.reset(seed=10_000)
    assert policy.act(obs, {}).shape == (3,)
    env.close()
    tuned = tr.train(
        "UCPR-v0",
        "ppo",
        tiny_config,
        n_timesteps=64,
        log_folder=tmp_path / "runs",
        env_kwargs=FAST_ENV,
        eval_freq=0,
        progress_bar=False,
        resume=run,
    )
    assert (tuned / "model.zip").is_file()


@pytest.mark.parametrize(
    ("argv", "match"),
    [
        (["--env", "UCPR-v0", "--expert", "pdi"], "unknown --expert 'pdi'"),
        (["--env", "UCPR-v1"], "did you mean 'UCPR-v0'"),
        (["--env", "UCPR-v0", "--episodes", "0"], "expected an integer > 0"),
        (["--env", "UCPR-v0", "--dagger", "-1"], "--dagger must be >= 0"),
        (["--env", "UCPR-v0", "--seed", "9990"], "held-out evaluation seeds"),
        (["--env", "UCPR-v0", "--lr", "nan"], "--lr must be"),
        (["--env", "UCPR-v0", "--obs-std-floor", "-0.1"], "--obs-std-floor must be"),
        (["--env", "UCPR-v0", "--config", "/nonexistent.yaml"], "does not exist"),
        (
            ["--env", "UCPR-v0", "--expert", "oracle", "--backend", "batched"],
            "--expert 'oracle' does not run on the batched backend",
        ),
        (["--env", "UCPR-v0", "--backend", "cuda"], "invalid choice: 'cuda'"),
        (["--env", "UCPR-v0", "--num-envs", "0"], "--num-envs: expected an integer > 0"),
    ],
)
def test_imitate_bad_input(tmp_path, capsys, argv, match):
    try:
        code = im.main([*argv, "-f", str(tmp_path), "--epochs", "1"])
    except SystemExit as exc:  # argparse errors
        code = exc.code
    assert code == 2
    err = capsys.readouterr().err.strip()
    assert match in err and "\n" not in err and "Traceback" not in err, err
    assert not (tmp_path / "bc").exists() or not any((tmp_path / "bc").iterdir())


def test_rollouts_save_load_round_trip_and_first(tmp_path):
    env = make_env_fn("UCPR-v0", FAST_ENV)
    data = im.collect(env, ZeroCorrection(), [3, 4])
    env.close()
    im.save_rollouts(tmp_path / "r.npz", data, {"env": "UCPR-v0", "seeds": [3, 4]})
    back, meta = im.load_rollouts(tmp_path / "r.npz")
    assert meta == {"env": "UCPR-v0", "seeds": [3, 4]}
    for name in ("obs", "expert_action", "episode", "reward"):
        np.testing.assert_array_equal(getattr(back, name), getattr(data, name))
    assert back.returns == pytest.approx(data.returns) and back.successes == data.successes
    one = back.first(1)
    assert len(one.returns) == 1 and len(one.obs) == int((data.episode == 0).sum())
    np.testing.assert_array_equal(one.obs, data.obs[data.episode == 0])
    (tmp_path / "bad.npz").write_bytes(b"not a zip")
    with pytest.raises(ValueError, match="bad.npz is not an expert-rollouts file"):
        im.load_rollouts(tmp_path / "bad.npz")


def test_layout_options_replay_the_range_of_the_split_only():
    from ucpr_gym.training.imitation.distil import layout_options

    env = make_env_fn("UCPR-Masts-v1", {})
    pool = env.unwrapped.bank.indices((1,), "train")
    opts = layout_options(env, (200, 204), range(3, 9))
    # seed e -> layout 200 + e mod 5, in the split's bank order
    assert [o["bank_index"] for o in opts] == [int(pool[200 + e % 5]) for e in range(3, 9)]
    _, info = env.reset(seed=3, options=opts[0])
    assert info["bank_index"] == int(pool[203])
    assert layout_options(env, None, range(3)) is None
    with pytest.raises(CliError, match=f"within 0-{len(pool) - 1}"):
        layout_options(env, (0, len(pool)), range(1))
    env.close()
    v0 = make_env_fn("UCPR-v0", FAST_ENV)
    with pytest.raises(CliError, match="no scenario bank"):
        layout_options(v0, (0, 1), range(1))
    v0.close()


def test_imitate_reuses_saved_expert_data_for_another_seed(tmp_path, tiny_config):
    common = dict(
        dagger_rounds=0, epochs=2, log_folder=tmp_path / "runs", env_kwargs=FAST_ENV, verbose=0
    )
    first = im.imitate("UCPR-v0", "integral", tiny_config, episodes=3, seed=0, **common)
    shared = first / "expert_rollouts.npz"
    data, meta = im.load_rollouts(shared)
    assert meta["seeds"] == [0, 1, 2] and meta["expert"] == "integral"
    second = im.imitate(
        "UCPR-v0", "integral", tiny_config, episodes=2, seed=1, expert_data=shared, **common
    )
    assert not (second / "expert_rollouts.npz").exists()  # nothing new collected
    cfg = yaml.safe_load((second / "config.yml").read_text())
    assert cfg["expert_data"] == str(shared) and cfg["expert_seeds"] == [0, 1]
    # The normalisation statistics are those of the file's first two episodes.
    from ucpr_gym.training.sb3.normalization import read_normalization

    stats = read_normalization(second)
    np.testing.assert_allclose(stats.obs_mean, data.first(2).obs.mean(axis=0), rtol=1e-6)
    # ... and their variances, floored at OBS_STD_FLOOR² (both cases occur in these data).
    var, floor = data.first(2).obs.var(axis=0), im.OBS_STD_FLOOR**2
    assert (var < floor).any() and (var > floor).any()
    np.testing.assert_allclose(stats.obs_var, np.maximum(var, floor), rtol=1e-5)
    # Expert data of other env kwargs, or too few episodes, are refused; nothing is written.
    before = sorted((tmp_path / "runs" / "bc").iterdir())
    with pytest.raises(CliError, match="recorded env_kwargs"):
        im.imitate(
            "UCPR-v0",
            "integral",
            tiny_config,
            episodes=2,
            expert_data=shared,
            **{**common, "env_kwargs": {"speed": 8.0}},
        )
    with pytest.raises(CliError, match="has 3 episodes, --episodes asks 4"):
        im.imitate("UCPR-v0", "integral", tiny_config, episodes=4, expert_data=shared, **common)
    assert sorted((tmp_path / "runs" / "bc").iterdir()) == before


@pytest.mark.parametrize(
    ("argv", "match"),
    [
        (["--env", "UCPR-v0", "--layouts", "5-2"], "expected FIRST-LAST"),
        (["--env", "UCPR-v0", "--layouts", "0-3"], "no scenario bank"),
        (["--env", "UCPR-Masts-v1", "--layouts", "0-2000"], "the train split has 2000 layouts"),
        (["--env", "UCPR-v0", "--expert-data", "/nonexistent.npz"], "--expert-data"),
    ],
)
def test_imitate_bad_layouts_and_expert_data(tmp_path, capsys, argv, match):
    test_imitate_bad_input(tmp_path, capsys, argv, match)


def test_expert_data_relayout_equals_a_collection_without_the_previous_action(tmp_path):
    from ucpr_gym.cli import expert_data

    seeds, opts = [7], [{"bank_index": 3, "any_split": True}]  # a test layout
    meta = {"env": "UCPR-Masts-v1", "expert": "mast_route", "layouts": None, "seeds": seeds}
    files = {}
    for prev in (True, False):
        env = make_env_fn("UCPR-Masts-v1", {"previous_action": prev})
        expert = [b for b in scripted_baselines(env) if b.name == "mast_route"][0]
        data = im.collect(env, expert, seeds, options=opts)
        env.close()
        files[prev] = tmp_path / f"prev_{prev}.npz"
        im.save_rollouts(files[prev], data, {**meta, "env_kwargs": {"previous_action": prev}})
    out = tmp_path / "joined.npz"
    argv = [str(out), str(files[True]), "--env-kwargs", "previous_action=false"]
    assert expert_data.main(argv) == 0
    got, got_meta = im.load_rollouts(out)
    want, _ = im.load_rollouts(files[False])
    assert got.obs.shape == want.obs.shape == (40, 71)
    np.testing.assert_array_equal(got.obs, want.obs)  # the same episode, the same entries
    np.testing.assert_array_equal(got.expert_action, want.expert_action)
    assert got_meta["env_kwargs"] == {"previous_action": False} and got_meta["seeds"] == seeds


def test_expert_data_joins_disjoint_seeds_only(tmp_path, capsys):
    from ucpr_gym.cli import expert_data

    env = make_env_fn("UCPR-v0", FAST_ENV)
    meta = {"env": "UCPR-v0", "expert": "zero", "layouts": None, "env_kwargs": FAST_ENV}
    paths = []
    for seeds in ([1, 2], [3]):
        paths.append(tmp_path / f"r{seeds[0]}.npz")
        im.save_rollouts(
            paths[-1], im.collect(env, ZeroCorrection(), seeds), {**meta, "seeds": seeds}
        )
    env.close()
    out = tmp_path / "all.npz"
    assert expert_data.main([str(out), *map(str, paths)]) == 0
    data, joined = im.load_rollouts(out)
    assert joined["seeds"] == [1, 2, 3] and sorted(set(data.episode)) == [0, 1, 2]
    first, _ = im.load_rollouts(paths[0])
    np.testing.assert_array_equal(data.first(2).obs, first.obs)
    for argv, match in (
        ([str(tmp_path / "again.npz"), str(paths[0]), str(paths[0])], "share episode seeds"),
        ([str(out), str(paths[0])], "exists"),
    ):
        assert expert_data.main(argv) == 2
        err = capsys.readouterr().err
        assert match in err and "Traceback" not in err
    assert not (tmp_path / "again.npz").exists()


@pytest.mark.parametrize(
    ("key", "value"),
    [
        ("frame_stack", 4),
        ("residual_on", "cascade"),
        ("asymmetric_critic", True),
        ("randomization_curriculum", 0.5),
    ],
)
def test_imitate_refuses_configs_it_cannot_honour(tmp_path, capsys, key, value):
    """A clone is fitted on single observations of the whole action: a history or a residual
    config is refused by name before any rollout, not trained as something else."""
    cfg = {"UCPR-v0": {**TINY_PPO["UCPR-v0"], key: value}}
    path = tmp_path / "ppo.yaml"
    path.write_text(yaml.safe_dump(cfg))
    code = im.main(["--env", "UCPR-v0", "--config", str(path), "-f", str(tmp_path / "runs")])
    assert code == 2
    err = capsys.readouterr().err.strip()
    assert f"{key} configs cannot be imitated" in err and "\n" not in err, err
    assert not (tmp_path / "runs").exists()  # no run folder begun


def test_ridge_weights_recover_a_linear_map_and_leave_the_bias_unpenalised():
    from ucpr_gym.training.sb3.regression import ridge_weights

    rng = np.random.default_rng(3)
    x = rng.normal(size=(200, 4))
    m, b = rng.normal(size=(4, 2)), np.array([0.5, -2.0])
    w = ridge_weights(x, x @ m + b, 0.0)
    np.testing.assert_allclose(w[:-1], m, atol=1e-10)
    np.testing.assert_allclose(w[-1], b, atol=1e-10)
    # A constant target is all bias, however large the penalty; the penalty shrinks the rest.
    w = ridge_weights(x, np.full((200, 2), 3.0), 10.0)
    np.testing.assert_allclose(w[-1], 3.0, atol=1e-10)
    np.testing.assert_allclose(w[:-1], 0.0, atol=1e-10)
    shrunk = ridge_weights(x, x @ m + b, 1.0)
    assert np.linalg.norm(shrunk[:-1]) < np.linalg.norm(m)


@pytest.mark.parametrize("quiet", [False, True])
def test_imitate_shows_progress_on_stderr_unless_no_progress(tmp_path, tiny_config, capsys, quiet):
    argv = ["--env", "UCPR-v0", "--expert", "integral", "--config", str(tiny_config)]
    argv += ["--episodes", "2", "--dagger", "1", "--dagger-episodes", "1", "--epochs", "1"]
    argv += ["-f", str(tmp_path / "runs"), "--env-kwargs", "speed=16"]
    assert im.main(argv + (["--no-progress"] if quiet else [])) == 0
    err = capsys.readouterr().err
    bars = ("expert: 100%", "2/2", "DAgger 1: 100%")
    assert all((bar in err) != quiet for bar in bars), err[-300:]
