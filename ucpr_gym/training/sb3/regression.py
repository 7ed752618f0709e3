"""Regression of an SB3 actor-critic: the actor's Gaussian mean and the critic's values (MSE).

Also the return targets of the critic: discounted returns and VecNormalize's reward statistics,
and the new PPO model and run folder of a fitted policy (:func:`new_fitted_run`,
:func:`write_fitted_run`).
"""

from __future__ import annotations

import csv
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from ucpr_gym.config_io import dump_yaml
from ucpr_gym.durable import naming_file
from ucpr_gym.errors import CliError
from ucpr_gym.training.run_folders import StagedRunDir
from ucpr_gym.training.sb3.factory import error_reason
from ucpr_gym.training.sb3.normalization import save_normalization

__all__ = [
    "discounted",
    "fit_actor",
    "fit_critic",
    "fit_linear_actor",
    "new_fitted_run",
    "reward_statistics",
    "ridge_weights",
    "write_fitted_run",
]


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
    import torch  # optional: torch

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


def ridge_weights(x: np.ndarray, y: np.ndarray, ridge: float) -> np.ndarray:
    """The closed-form ridge regression of ``y`` (rows, outputs) on ``x`` (rows, features) with
    a bias: weights (features + 1, outputs), the bias last, minimising
    ``|[x 1] W − y|² + ridge · rows · |W without the bias|²`` (pure numpy, float64)."""
    a = np.c_[np.asarray(x, dtype=np.float64), np.ones(len(x))]
    penalty = ridge * len(a) * np.eye(a.shape[1])
    penalty[-1, -1] = 0.0
    return np.linalg.solve(a.T @ a + penalty, a.T @ np.asarray(y, dtype=np.float64))


def fit_linear_actor(
    policy: Any, obs: np.ndarray, target: np.ndarray, val: np.ndarray, ridge: float
) -> tuple[float, float]:
    """The ridge regression of ``target`` on ``obs`` (normalised) written into the action
    layer of a linear SB3 actor (``net_arch: []``); (train, validation) MSE of the mean.

    Fitted on the rows not in ``val`` by :func:`ridge_weights`, in closed form: the exact
    minimiser, where Adam would stop near it.
    """
    import torch  # optional: torch

    w = ridge_weights(obs[~val], target[~val], ridge)
    layer = policy.action_net
    with torch.no_grad():
        layer.weight.copy_(torch.as_tensor(w[:-1].T, dtype=layer.weight.dtype))
        layer.bias.copy_(torch.as_tensor(w[-1], dtype=layer.bias.dtype))

    def mse(rows: np.ndarray) -> float:
        if not rows.any():
            return float("nan")
        with torch.no_grad():
            z = torch.as_tensor(obs[rows], dtype=torch.float32)
            mean = policy.get_distribution(z).distribution.mean.numpy()
        return float(np.mean((mean - target[rows]) ** 2))

    return mse(~val), mse(val)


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


def new_fitted_run(
    config: Path,
    policy: str,
    venv: Any,
    seed: int,
    hyper: dict[str, Any],
    root: Path,
    env_id: str,
) -> tuple[Any, StagedRunDir]:
    """A new PPO model of ``policy`` on ``venv`` for a fitted policy (hyperparameters PPO
    refuses raise a CliError naming ``config``) and its run folder, staged in ``root`` and
    published as ``root/<env_id>_<k>`` (:class:`~ucpr_gym.training.run_folders.StagedRunDir`).

    Sets torch to one thread, as ``ucpr train`` does: the fits are small MLPs, and a second
    thread on two busy cores made them several times slower."""
    import torch  # optional: torch
    from stable_baselines3 import PPO  # optional: stable_baselines3

    torch.set_num_threads(1)

    try:
        model = PPO(policy, venv, seed=seed, verbose=0, **hyper)
    except Exception as err:  # hyperparameters PPO refuses
        raise CliError(f"{config}: cannot build ppo ({error_reason(err)})") from None
    return model, StagedRunDir(root, env_id)


def write_fitted_run(
    run: Path,
    model: Any,
    norm: Any | None,
    rows: list[dict[str, Any]],
    resolved: dict[str, Any],
    command: str,
    started_s: float | None = None,
) -> None:
    """Write a fitted policy's run folder (what ``agents.evaluate --model`` reads):
    ``model.zip``, ``vecnormalize.*`` (if ``norm``), ``imitation.csv`` (one row per round),
    ``config.yml`` (``resolved``) and ``command.txt``.

    ``config.yml`` also records, as ``ucpr train`` does, ``n_timesteps_trained``: the env
    steps the last fit saw (its ``samples``: every labelled step, an expert's reused ones
    included), and ``wall_time_s``: seconds since ``started_s`` (``time.perf_counter()`` at
    the run's start; the run folder's :attr:`~ucpr_gym.training.run_folders.StagedRunDir.
    started_s`), when given."""
    resolved = {**resolved, "n_timesteps_trained": int(rows[-1]["samples"])}
    if started_s is not None:
        resolved["wall_time_s"] = round(time.perf_counter() - started_s, 3)
    with naming_file(run / "model.zip"):
        model.save(str(run / "model.zip"))
    if norm is not None:
        save_normalization(norm, run)
    with open(run / "imitation.csv", "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    (run / "config.yml").write_text(dump_yaml(resolved))
    (run / "command.txt").write_text(command + "\n")
