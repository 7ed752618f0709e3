"""Distil a scripted baseline into an SB3 PPO policy: behaviour cloning, then DAgger.

    ucpr imitate --env UCPR-Masts-v0 [--expert mast_planner] [--config FILE]
        [--episodes 60] [--dagger 2] [--dagger-episodes 30] [--epochs 30] [--seed 0]
        [-f runs] [--env-kwargs key=value ...]

(``python -m agents.imitate ...`` in a repository checkout.)
The expert (a scripted baseline of the env, by name) drives ``--episodes`` episodes; the
policy is fitted to its actions (mean-squared error of the Gaussian mean, the action
``predict(deterministic=True)`` returns). Each DAgger round then lets the *policy* drive
``--dagger-episodes`` episodes, labels every state it visits with the expert's action,
aggregates and refits (Ross et al., 2011), so the policy learns to recover from its own
mistakes, not only the expert's states. The network, its initial log-std and the
observation normalisation follow the PPO config (default ``configs/agents/ppo_<task>.yaml``),
so the result is an ordinary PPO run folder: ``ucpr evaluate --model`` scores it and
``ucpr train --algo ppo --resume`` fine-tunes it with reinforcement learning.

Writes ``<log-folder>/bc/<env>_<k>/``: ``model.zip``, ``vecnormalize.pkl`` (observation
statistics of the expert's episodes), ``config.yml``, ``command.txt`` and ``imitation.csv``
(per round: samples, train/validation loss, return and success of the episodes collected).
The critic is then fitted to the discounted returns of all collected episodes (rewards
normalised as VecNormalize would), so that PPO fine-tuning does not start from a random
critic.
Episode seeds are ``seed, seed+1, …`` and must stay below the held-out evaluation seeds
(10,000).
"""

from __future__ import annotations

import csv
import shlex
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from ucpr_gym.baselines import scripted_baselines
from ucpr_gym.cli.command import CliError, ErrorParser, positive_int, run_guarded
from ucpr_gym.training.factory import (
    check_env_id,
    default_config_path,
    load_hyperparams,
    make_env_fn,
    next_run_dir,
    parse_env_kwargs,
    require_extra,
)

__all__ = [
    "Rollouts",
    "collect",
    "discounted",
    "fit_actor",
    "fit_critic",
    "imitate",
    "main",
    "reward_statistics",
]

HELD_OUT_SEED = 10_000
VALIDATION_SHARE = 0.1


@dataclass
class Rollouts:
    """States visited, the expert's action in each, and per-episode outcomes."""

    obs: np.ndarray
    expert_action: np.ndarray
    episode: np.ndarray  # index of the episode each sample belongs to
    reward: np.ndarray  # reward of the step taken from each observation
    returns: list[float]
    successes: list[bool]


def collect(
    env: Any,
    expert: Any,
    seeds: Sequence[int],
    driver: Callable[[np.ndarray], np.ndarray] | None = None,
) -> Rollouts:
    """Run one episode per seed; label every observation with ``expert.act``.

    ``driver`` (observation → action) steps the env instead of the expert (DAgger); the
    expert is still asked at every step, so a stateful expert (a planner that holds its
    target) keeps its state along the driver's states. DAgger labels are only consistent when
    the expert's action is a function of what the policy observes: the ``pid`` integrator's
    action depends on its integral, which the observation holds only while the pid itself
    drives (measured on UCPR-v0: validation MSE 8e-6 after plain cloning, 0.19 after two
    DAgger rounds), so clone it with ``--dagger 0``.
    """
    obs_l, act_l, ep_l, rew_l, returns, successes = [], [], [], [], [], []
    start = 0
    for i, seed in enumerate(seeds):
        obs, info = env.reset(seed=int(seed))
        expert.reset()
        done, ret = False, 0.0
        while not done:
            label = np.asarray(expert.act(obs, info), dtype=np.float32)
            obs_l.append(obs)
            act_l.append(label)
            action = label if driver is None else driver(obs)
            obs, r, term, trunc, info = env.step(action)
            rew_l.append(float(r))
            ret += float(r)
            done = term or trunc
        ep_l.append(np.full(len(obs_l) - start, i))
        start = len(obs_l)
        returns.append(ret)
        successes.append(bool(info.get("is_success", False)))
    return Rollouts(
        np.asarray(obs_l, np.float32),
        np.asarray(act_l, np.float32),
        np.concatenate(ep_l),
        np.asarray(rew_l),
        returns,
        successes,
    )


def _regress(
    policy: Any,
    params: list,
    predict: Callable[[Any], Any],
    obs: np.ndarray,
    target: np.ndarray,
    epochs: int,
    batch_size: int,
    lr: float,
    seed: int,
) -> Any:
    """Minibatch Adam on ``mean((predict(x) − y)²)`` over ``params``; returns the loss fn."""
    import torch

    torch.manual_seed(seed)
    rng = np.random.default_rng(seed)
    opt = torch.optim.Adam(params, lr=lr)
    x = torch.as_tensor(obs, dtype=torch.float32)
    y = torch.as_tensor(target, dtype=torch.float32)

    def mse(xb: Any, yb: Any) -> Any:
        return ((predict(xb) - yb) ** 2).mean()

    policy.set_training_mode(True)
    for _ in range(epochs):
        order = rng.permutation(len(x))
        for start in range(0, len(x), batch_size):
            idx = torch.as_tensor(order[start : start + batch_size])
            loss = mse(x[idx], y[idx])
            opt.zero_grad()
            loss.backward()
            opt.step()
    policy.set_training_mode(False)

    def evaluate(o: np.ndarray, t: np.ndarray) -> float:
        with torch.no_grad():
            return float(
                mse(
                    torch.as_tensor(o, dtype=torch.float32), torch.as_tensor(t, dtype=torch.float32)
                )
            )

    return evaluate


def fit_actor(
    policy: Any,
    obs: np.ndarray,
    target: np.ndarray,
    epochs: int,
    batch_size: int = 256,
    lr: float = 1e-3,
    seed: int = 0,
    val_obs: np.ndarray | None = None,
    val_target: np.ndarray | None = None,
) -> tuple[float, float]:
    """Fit the Gaussian mean of an SB3 actor-critic ``policy`` to ``target`` (MSE).

    Only the actor (its feature extractor, policy MLP and action layer) is trained; the
    log-std and the critic keep their values. ``obs`` must already be normalised.
    Returns the final (train, validation) mean-squared errors (validation NaN if none).
    """
    params = [
        p
        for name, p in policy.named_parameters()
        if not name.startswith(
            ("value_net", "mlp_extractor.value_net", "log_std", "vf_features_extractor")
        )
    ]
    loss = _regress(
        policy,
        params,
        lambda x: policy.get_distribution(x).distribution.mean,
        obs,
        target,
        epochs,
        batch_size,
        lr,
        seed,
    )
    val = float("nan") if val_obs is None or len(val_obs) == 0 else loss(val_obs, val_target)
    return loss(obs, target), val


def discounted(reward: np.ndarray, episode: np.ndarray, gamma: float) -> np.ndarray:
    """Per-sample discounted return ``Σ_j γ^j r_{t+j}`` to the end of its episode."""
    out = np.empty(len(reward))
    acc, last = 0.0, None
    for t in range(len(reward) - 1, -1, -1):
        if episode[t] != last:
            acc, last = 0.0, episode[t]
        acc = reward[t] + gamma * acc
        out[t] = acc
    return out


def reward_statistics(norm: Any, reward: np.ndarray, episode: np.ndarray) -> None:
    """Set ``norm.ret_rms`` as VecNormalize would have after seeing these episodes.

    VecNormalize divides rewards by the std of the running discounted return
    ``R_t = γ R_{t−1} + r_t`` (reset at episode starts); the batch update is exact.
    """
    running = np.empty(len(reward))
    acc, last = 0.0, None
    for t in range(len(reward)):
        if episode[t] != last:
            acc, last = 0.0, episode[t]
        acc = norm.gamma * acc + reward[t]
        running[t] = acc
    norm.ret_rms.update(running)


def fit_critic(
    policy: Any,
    obs: np.ndarray,
    target: np.ndarray,
    epochs: int,
    batch_size: int = 256,
    lr: float = 1e-3,
    seed: int = 0,
) -> float:
    """Fit the value head of ``policy`` to ``target`` returns (MSE); the actor is untouched.

    So that PPO fine-tuning starts with advantages that mean something instead of a random
    critic's. Returns the final mean-squared error.
    """
    params = [
        p
        for name, p in policy.named_parameters()
        if name.startswith(("value_net", "mlp_extractor.value_net"))
    ]
    loss = _regress(
        policy,
        params,
        lambda x: policy.predict_values(x).flatten(),
        obs,
        target,
        epochs,
        batch_size,
        lr,
        seed,
    )
    return loss(obs, target)


def _expert(env: Any, name: str) -> Any:
    experts = {b.name: b for b in scripted_baselines(env)}
    if name not in experts:
        raise CliError(
            f"unknown --expert {name!r} for {env.spec.id if env.spec else env}; "
            f"valid: {', '.join(experts)}"
        )
    return experts[name]


def imitate(
    env_id: str,
    expert_name: str | None = None,
    config: Path | None = None,
    episodes: int = 60,
    dagger_rounds: int = 2,
    dagger_episodes: int = 30,
    epochs: int = 30,
    seed: int = 0,
    log_folder: Path = Path("runs"),
    env_kwargs: dict[str, Any] | None = None,
    lr: float = 1e-3,
    command: str | None = None,
    verbose: int = 1,
) -> Path:
    """Behaviour cloning + DAgger from a scripted baseline; returns the run folder."""
    check_env_id(env_id)
    require_extra(("stable_baselines3", "torch"))
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    for name, value in (
        ("episodes", episodes),
        ("dagger_episodes", dagger_episodes),
        ("epochs", epochs),
    ):
        if value <= 0:
            raise CliError(f"--{name.replace('_', '-')} must be > 0, got {value}")
    if dagger_rounds < 0:
        raise CliError(f"--dagger must be >= 0, got {dagger_rounds}")
    n_total = episodes + dagger_rounds * dagger_episodes
    if seed < 0 or seed + n_total > HELD_OUT_SEED:
        raise CliError(
            f"episode seeds {seed}…{seed + n_total - 1} must lie in 0…"
            f"{HELD_OUT_SEED - 1} (held-out evaluation seeds start at "
            f"{HELD_OUT_SEED})"
        )
    config = Path(config) if config is not None else default_config_path("ppo", env_id)
    raw, hyper = load_hyperparams(config, "ppo", env_id)
    kwargs = {**hyper.pop("env_kwargs", {}), **(env_kwargs or {})}
    if hyper.pop("residual_on", None) is not None:
        raise CliError(
            f"{config}: residual_on configs cannot be imitated (the expert is the whole action)"
        )
    normalize = hyper.pop("normalize", False)
    norm_kwargs = normalize if isinstance(normalize, dict) else {}
    for key in ("n_timesteps", "n_envs"):
        hyper.pop(key, None)
    policy_name = hyper.pop("policy", "MlpPolicy")

    env = make_env_fn(env_id, kwargs)
    run = None
    try:
        expert = _expert(env, expert_name or scripted_baselines(env)[-1].name)
        venv = DummyVecEnv([lambda: make_env_fn(env_id, kwargs)])
        run = next_run_dir(Path(log_folder) / "bc", env_id)
        model = PPO(policy_name, venv, seed=seed, verbose=0, **hyper)

        next_seed = seed
        data = collect(env, expert, range(next_seed, next_seed + episodes))
        next_seed += episodes
        norm = VecNormalize(
            venv, training=False, **{"norm_obs": True, "norm_reward": True, **norm_kwargs}
        )
        norm.norm_reward = bool(normalize) and norm.norm_reward
        if normalize:
            norm.obs_rms.mean = data.obs.mean(axis=0).astype(np.float64)
            norm.obs_rms.var = data.obs.var(axis=0).astype(np.float64)
            norm.obs_rms.count = float(len(data.obs))

        def normalized(obs: np.ndarray) -> np.ndarray:
            return norm.normalize_obs(obs).astype(np.float32) if normalize else obs

        def driver(obs: np.ndarray) -> np.ndarray:
            return model.predict(normalized(obs), deterministic=True)[0]

        rows = []
        all_obs, all_act, all_ep, all_rew = (
            data.obs,
            data.expert_action,
            data.episode,
            data.reward,
        )
        for round_k in range(dagger_rounds + 1):
            if round_k > 0:
                data = collect(
                    env, expert, range(next_seed, next_seed + dagger_episodes), driver=driver
                )
                next_seed += dagger_episodes
                offset = all_ep.max() + 1
                all_obs = np.concatenate([all_obs, data.obs])
                all_act = np.concatenate([all_act, data.expert_action])
                all_ep = np.concatenate([all_ep, data.episode + offset])
                all_rew = np.concatenate([all_rew, data.reward])
            n_ep = int(all_ep.max()) + 1
            val_eps = (
                np.arange(n_ep)[:: max(int(round(1 / VALIDATION_SHARE)), 1)]
                if n_ep >= 2
                else np.array([], dtype=int)
            )
            val = np.isin(all_ep, val_eps)
            x = normalized(all_obs)
            train_loss, val_loss = fit_actor(
                model.policy,
                x[~val],
                all_act[~val],
                epochs,
                lr=lr,
                seed=seed + round_k,
                val_obs=x[val],
                val_target=all_act[val],
            )
            rows.append(
                {
                    "round": round_k,
                    "driver": "expert" if round_k == 0 else "policy",
                    "episodes": len(data.returns),
                    "samples": len(all_obs),
                    "train_mse": train_loss,
                    "val_mse": val_loss,
                    "mean_return": float(np.mean(data.returns)),
                    "success_rate": float(np.mean(data.successes)),
                }
            )
            if verbose:
                r = rows[-1]
                print(
                    f"round {round_k} ({r['driver']} drove {r['episodes']} episodes: return "
                    f"{r['mean_return']:.1f}, success {r['success_rate']:.2f}); "
                    f"{r['samples']} samples, train MSE {train_loss:.4g}, "
                    f"validation MSE {val_loss:.4g}"
                )
        # The critic learns the discounted return of the (normalised) rewards of every episode.
        if norm.norm_reward:
            reward_statistics(norm, all_rew, all_ep)
        value_target = discounted(norm.normalize_reward(all_rew), all_ep, model.gamma)
        value_mse = fit_critic(
            model.policy, normalized(all_obs), value_target, epochs, lr=lr, seed=seed
        )
        if verbose:
            print(f"critic: value MSE {value_mse:.4g} (return std {float(value_target.std()):.3g})")
        model.save(str(run / "model.zip"))
        if normalize:
            norm.training = True  # so that `ucpr train --resume` keeps updating it
            norm.save(str(run / "vecnormalize.pkl"))
        with open(run / "imitation.csv", "w", newline="") as fh:
            writer = csv.DictWriter(fh, fieldnames=list(rows[0]))
            writer.writeheader()
            writer.writerows(rows)
        resolved = {
            "env": env_id,
            "algo": "ppo",
            "method": "bc+dagger",
            "expert": expert.name,
            "config": str(config),
            "seed": seed,
            "episodes": episodes,
            "dagger_rounds": dagger_rounds,
            "dagger_episodes": dagger_episodes,
            "epochs": epochs,
            "lr": lr,
            "env_kwargs": kwargs,
            "residual_on": None,
            "seeds": [seed, seed + n_total - 1],
            "hyperparams": raw,
        }
        (run / "config.yml").write_text(yaml.safe_dump(resolved, sort_keys=False))
        (run / "command.txt").write_text(
            (command or "ucpr_gym.training.imitate.imitate(...)") + "\n"
        )
        venv.close()
    except BaseException:
        if run is not None and not (run / "model.zip").is_file():
            for f in sorted(run.rglob("*"), reverse=True):
                f.unlink() if f.is_file() else f.rmdir()
            run.rmdir()
        raise
    finally:
        env.close()
    return run


def build_parser(prog: str = "ucpr imitate") -> ErrorParser:
    """The command-line options of ``ucpr imitate``."""
    parser = ErrorParser(prog=prog, description=__doc__.splitlines()[0])
    parser.add_argument("--env", required=True, help="environment id, e.g. UCPR-Masts-v0")
    parser.add_argument(
        "--expert",
        default=None,
        help="scripted baseline to imitate (default: the env's last, i.e. cascade / mast_planner)",
    )
    parser.add_argument(
        "--config",
        type=Path,
        default=None,
        help="PPO hyperparameter YAML (default: the shipped configs/agents/ppo_<task>.yaml)",
    )
    parser.add_argument("--episodes", type=positive_int, default=60, help="expert-driven episodes")
    parser.add_argument("--dagger", type=int, default=2, help="DAgger rounds (0: plain BC)")
    parser.add_argument(
        "--dagger-episodes",
        type=positive_int,
        default=30,
        help="policy-driven episodes per DAgger round",
    )
    parser.add_argument(
        "--epochs", type=positive_int, default=30, help="passes over the aggregated data per round"
    )
    parser.add_argument("--lr", type=float, default=1e-3, help="Adam learning rate")
    parser.add_argument(
        "--seed", type=int, default=0, help="episode seeds are seed, seed+1, … (below 10000)"
    )
    parser.add_argument(
        "-f", "--log-folder", type=Path, default=Path("runs"), help="root of the run folders"
    )
    parser.add_argument(
        "--env-kwargs",
        nargs="*",
        default=None,
        metavar="KEY=VALUE",
        help="environment arguments, values parsed as YAML; they override the config's "
        "env_kwargs (default: none)",
    )
    return parser


def main(argv: Sequence[str] | None = None, prog: str = "ucpr imitate") -> int:
    """Run the command with ``argv`` (default ``sys.argv[1:]``); returns the exit code."""
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser(prog)
    args = parser.parse_args(argv)
    command = shlex.join([*prog.split(), *argv])

    def body() -> int:
        if not (args.lr > 0 and np.isfinite(args.lr)):
            raise CliError(f"--lr must be a finite number > 0, got {args.lr}")
        run = imitate(
            args.env,
            args.expert,
            args.config,
            args.episodes,
            args.dagger,
            args.dagger_episodes,
            args.epochs,
            args.seed,
            args.log_folder,
            parse_env_kwargs(args.env_kwargs),
            args.lr,
            command,
        )
        print(f"run saved to {run}")
        return 0

    return run_guarded(body, parser.prog)


if __name__ == "__main__":
    sys.exit(main())
