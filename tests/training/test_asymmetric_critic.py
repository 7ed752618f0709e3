"""``asymmetric_critic: true``: the critic reads the episode's draw, the actor only the env's
observation, and what is deployed is that actor alone."""

from __future__ import annotations

import json

import numpy as np
import pytest
import torch
import yaml

import ucpr_gym  # noqa: F401  (registers the ids)
from agents import evaluate as ev
from agents import train as tr
from agents.common import make_env_fn
from tests.tiny_ppo import FAST_ENV, ppo_config, train_tiny
from ucpr_gym.envs.tracking.privileged import N_PRIVILEGED, PRIVILEGED_NAMES, privileged_features
from ucpr_gym.errors import CliError
from ucpr_gym.training.options.asymmetric_policy import AsymmetricActorCriticPolicy
from ucpr_gym.training.options.privileged_vec import PrivilegedObservation
from ucpr_gym.training.sb3.factory import algo_class
from ucpr_gym.training.sb3.model_zip import export_actor
from ucpr_gym.training.sb3.numpy_actor import load_actor
from ucpr_gym.training.sb3.vec_envs import make_native_vec_env


def _config(tmp_path, **extra):
    return ppo_config(tmp_path, asymmetric_critic=True, **extra)


def _domain(seed=0):
    env = make_env_fn("UCPR-v0", FAST_ENV)
    env.reset(seed=seed)
    d, nominal = env.unwrapped.domain, env.unwrapped.nominal
    env.close()
    return d, nominal


def test_the_features_are_the_draw_in_their_units():
    d, nominal = _domain(3)
    f = privileged_features([d, d], nominal, np.array([0.0, 0.25]))
    assert f.shape == (2, N_PRIVILEGED) == (2, len(PRIVILEGED_NAMES)) and f.dtype == np.float32
    names = {n: i for i, n in enumerate(PRIVILEGED_NAMES)}
    r = d.robot
    assert f[0, names["mass"]] == pytest.approx(
        r.end_effector_mass_kg / nominal.end_effector_mass_kg - 1, rel=1e-6
    )
    assert f[0, names["winch_lag"]] == pytest.approx(r.winch.lag_s / nominal.winch.lag_s - 1)
    np.testing.assert_allclose(f[1, 4:7], 1e3 * d.mast_angle_offset_rad, rtol=1e-6)
    np.testing.assert_allclose(f[1, 7:10], 1e3 * d.mast_height_offset_m, rtol=1e-6)
    # the sine entries are the winch vibration the simulator adds at that time, in mm
    np.testing.assert_allclose(f[1, 10:13], 1e3 * d.vibration_m(0.25), rtol=1e-5, atol=1e-7)
    np.testing.assert_allclose(
        np.hypot(f[:, 10:13], f[:, 13:16]),
        1e3 * np.broadcast_to(d.vibration_amplitude_m, (2, 3)),
        rtol=1e-5,
        atol=1e-7,
    )
    with pytest.raises(ValueError, match="t_s has 1 times for 2 domains"):
        privileged_features([d, d], nominal, np.zeros(1))


def test_each_observation_carries_the_draw_of_its_own_episode():
    """Across episode ends: the returned observation has the new episode's draw, the
    terminal observation the ended one's, and the first entries are the env's own."""
    plain = make_native_vec_env("UCPR-v0", 2, 7, FAST_ENV)
    wrapped = PrivilegedObservation(make_native_vec_env("UCPR-v0", 2, 7, FAST_ENV))
    d = plain.observation_space.shape[0]
    assert wrapped.observation_space.shape == (d + N_PRIVILEGED,)
    base = wrapped._base
    np.testing.assert_array_equal(wrapped.reset()[:, :d], plain.reset())
    actions = np.zeros((2, 3), dtype=np.float32)
    ended = 0
    for _ in range(260):
        old, k_old = list(base.episodes.domains), base.episodes.k.copy()
        obs_p, _, done_p, info_p = plain.step(actions)
        obs, _, done, info = wrapped.step(actions)
        np.testing.assert_array_equal(obs[:, :d], obs_p)
        np.testing.assert_array_equal(done, done_p)
        now = privileged_features(
            base.episodes.domains, base.template.nominal, base.episodes.k * base.dt
        )
        np.testing.assert_array_equal(obs[:, d:], now)
        for i in np.flatnonzero(done):
            ended += 1
            assert base.episodes.domains[i] is not old[i]  # the next episode's draw
            final = info[i]["terminal_observation"]
            np.testing.assert_array_equal(final[:d], info_p[i]["terminal_observation"])
            expected = privileged_features(
                [old[i]], base.template.nominal, np.array([(k_old[i] + 1) * base.dt])
            )[0]
            np.testing.assert_array_equal(final[d:], expected)
    assert ended >= 2
    plain.close()
    wrapped.close()


def test_the_actor_never_reads_the_draw_and_the_critic_does():
    from gymnasium import spaces

    d = 5
    space = spaces.Box(-np.inf, np.inf, (d + N_PRIVILEGED,), np.float32)
    act = spaces.Box(-1, 1, (3,), np.float32)
    policy = AsymmetricActorCriticPolicy(
        space, act, lambda _: 1e-3, actor_inputs=d, net_arch=[16, 16]
    )
    x = torch.randn(4, d + N_PRIVILEGED)
    y = x.clone()
    y[:, d:] += 10 * torch.randn(4, N_PRIVILEGED)
    with torch.no_grad():
        np.testing.assert_array_equal(
            policy.get_distribution(x).distribution.mean,
            policy.get_distribution(y).distribution.mean,
        )
        assert not torch.allclose(policy.predict_values(x), policy.predict_values(y))
    assert policy.mlp_extractor.policy_net[0].in_features == d
    assert policy.mlp_extractor.value_net[0].in_features == d + N_PRIVILEGED
    with pytest.raises(ValueError, match="actor_inputs must be in 1…24"):
        AsymmetricActorCriticPolicy(space, act, lambda _: 1e-3, actor_inputs=d + 20)


def test_a_run_deploys_the_actor_alone_and_its_zip_exports_the_same(tmp_path):
    run = train_tiny(tmp_path, _config(tmp_path, residual_on="cascade"))
    cfg = yaml.safe_load((run / "config.yml").read_text())
    assert cfg["asymmetric_critic"] is True
    env = make_env_fn("UCPR-v0", FAST_ENV)
    d = env.observation_space.shape[0]
    written = load_actor(run)
    assert written.observation_space == env.observation_space
    assert written.normalization.mean.shape == (d,)
    spec = json.loads((run / "actor.json").read_text())
    assert spec["observation"]["shape"] == [d]
    # the zip loads without unpickling (the project's policy class) and exports the same
    again = export_actor(run, algo_class("ppo"))
    for a, b in zip(again.actor.weights, written.actor.weights, strict=True):
        np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(again.normalization.mean, written.normalization.mean)
    # evaluation runs that actor, on the env's own observation, as a residual on the cascade
    policy, _ = ev.load_model_policy(run, env)
    assert policy.model is None and policy.base is not None
    obs, info = env.reset(seed=5000)
    policy.reset()
    for _ in range(3):
        obs, _, terminated, truncated, info = env.step(policy.act(obs, info))
        assert not (terminated or truncated)
    env.close()


@pytest.mark.parametrize(
    ("algo", "env_id", "vec_env", "extra", "message"),
    [
        ("ppo", "UCPR-v0", "dummy", {}, "needs UCPR-v0 on --vec-env native, got UCPR-v0 on dummy"),
        ("ppo", "UCPR-Masts-v1", None, {}, "needs UCPR-v0 on --vec-env native, got UCPR-Masts-v1"),
        ("ppo", "UCPR-v0", None, {"asymmetric_critic": "yes"}, "must be true or false, got 'yes'"),
    ],
)
def test_where_it_cannot_apply_it_is_refused_before_any_folder(
    tmp_path, algo, env_id, vec_env, extra, message
):
    path = ppo_config(tmp_path, env_id, **{"asymmetric_critic": True, **extra})
    with pytest.raises((CliError, ValueError), match=message):
        tr.train(
            env_id, algo, path, log_folder=tmp_path / "runs", vec_env=vec_env, progress_bar=False
        )
    assert not (tmp_path / "runs").exists()


def test_an_off_policy_learner_is_refused(tmp_path):
    path = tmp_path / "sac.yaml"
    path.write_text(yaml.safe_dump({"UCPR-v0": {"n_timesteps": 64, "asymmetric_critic": True}}))
    with pytest.raises(CliError, match="asymmetric_critic is for ppo"):
        tr.train("UCPR-v0", "sac", path, log_folder=tmp_path / "runs", progress_bar=False)
    assert not (tmp_path / "runs").exists()


def test_a_run_resumes_as_asymmetric_and_only_as_asymmetric(tmp_path):
    run = train_tiny(tmp_path, _config(tmp_path))
    again = tr.train(
        "UCPR-v0",
        "ppo",
        _config(tmp_path),
        log_folder=tmp_path / "again",
        env_kwargs=FAST_ENV,
        eval_freq=0,
        resume=run,
        progress_bar=False,
    )
    assert yaml.safe_load((again / "config.yml").read_text())["asymmetric_critic"] is True
    assert load_actor(again).observation_space == load_actor(run).observation_space
    (tmp_path / "plain").mkdir()
    plain = ppo_config(tmp_path / "plain", asymmetric_critic=False)
    with pytest.raises(CliError, match="was trained with asymmetric_critic=True; the config in"):
        tr.train(
            "UCPR-v0",
            "ppo",
            plain,
            log_folder=tmp_path / "refused",
            env_kwargs=FAST_ENV,
            resume=run,
            progress_bar=False,
        )
    assert not (tmp_path / "refused").exists()
