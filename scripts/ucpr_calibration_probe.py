"""How well can the UCPR-v0 mast calibration be identified from what a policy sees? A linear probe.

    python scripts/ucpr_calibration_probe.py [--fit-seeds 0-199] [--seeds 5000-5019]
        [--backend pybullet|batched] [--mlp]

Runs the ``cascade`` on ``UCPR-v0`` (PyBullet, default kwargs) and records every observation
with the episode's true mast offsets θ (3 angle offsets in mrad, 3 height offsets in mm:
the calibration that ``scripts/ucpr_oracle_knowledge.py`` shows the oracle's edge rests on).
A ridge regression maps the history's *episode features* at step k to θ: the first
observation, the current one, and the running means (from step 0 to k) of the products of
the measured error, tensions, winch encoders and correction with (1, sin, cos) of the loop
phase and of twice it. It is fitted on every 5th step of the training seeds and scored on
the validation seeds: the printed RMS error of θ̂ per component at a few steps, against the
spread of θ itself (what knowing nothing scores). Seeds below 10000 only.

``--backend batched`` records the training episodes on the batched numpy backend (the same
episodes as PyBullet's, step for step: thousands in a minute; an episode that terminates
early is left out and counted); the validation episodes are always PyBullet's. ``--mlp``
(needs torch, the ``train`` extra) also fits a 256 × 256 ELU network with Adam to the same
rows, plus the step's fraction of the episode: whether a non-linear map of the same history
identifies more. The first rows, ``least squares``, are the scripted estimate of the
``calibrating_cascade`` baseline (:mod:`ucpr_gym.baselines.calibration`: recursive least
squares on the cable-length residual of the model, no training), run on the same episodes.
"""

from __future__ import annotations

import argparse

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode

import ucpr_gym  # noqa: F401  (registers the ids)
from ucpr_gym.baselines.calibration import MastOffsetEstimator
from ucpr_gym.baselines.tracking import CascadeController
from ucpr_gym.seeds import seed_range_below_held_out
from ucpr_gym.training.sb3.regression import ridge_weights

RIDGE = 1e-3
#: Every STRIDE-th step of each training episode is a row of the fits.
STRIDE = 5
#: Observation entries whose products with the phase harmonics are averaged over the history.
SIGNALS = (
    *(f"err_{a}" for a in "xyz"),
    *(f"tension_{i}" for i in (1, 2, 3)),
    *(f"winch_length_{i}" for i in (1, 2, 3)),
    *(f"correction_{a}" for a in "xyz"),
)
#: Steps at which θ̂ is scored.
REPORT_STEPS = (0, 5, 25, 50, 100, 250, 499)
THETA_NAMES = ("angle 1", "angle 2", "angle 3", "height 1", "height 2", "height 3")


def _seeds(text: str, flag: str = "--seeds") -> list[int]:
    return seed_range_below_held_out(text, flag)


def record(
    env: gym.Env, seed: int, estimate: bool = True
) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """The cascade's episode: observations (steps, obs) before each action, θ (6,) and (with
    ``estimate``; None without) the scripted least-squares estimate θ̂ (steps, 6) of the
    ``calibrating_cascade``'s :class:`~ucpr_gym.baselines.calibration.MastOffsetEstimator`,
    fed alongside the cascade with what that controller reads of the same steps (it does not
    act)."""
    obs, info = env.reset(seed=seed)
    d = env.unwrapped.domain
    theta = np.r_[d.mast_angle_offset_rad * 1e3, d.mast_height_offset_m * 1e3]
    ctrl = CascadeController.for_env(env)
    ctrl.reset()
    estimator = MastOffsetEstimator.for_env(env) if estimate else None
    keys = ("winch_length_m", "reference_tension_n", "p_ref_m", "measured_error_m")
    rows, estimates, done = [], [], False
    while not done:
        rows.append(obs)
        if estimator is not None:
            step = estimator.update(*(np.asarray(info[k])[None] for k in keys))
            estimates.append(step[0] * 1e3)
        obs, _, terminated, truncated, info = env.step(ctrl.act(obs, info))
        done = terminated or truncated
    return np.asarray(rows, float), theta, np.asarray(estimates) if estimate else None


def record_batched(seeds: list[int], num_envs: int = 64) -> tuple[list, list, int]:
    """:func:`record` for consecutive ``seeds`` on the batched backend, ``num_envs`` at a
    time: (observations, θ, number of episodes left out because they terminated early)."""
    runs_obs, runs_theta, dropped = [], [], 0
    for start in range(0, len(seeds), num_envs):
        chunk = seeds[start : start + num_envs]
        vec = gym.make_vec("UCPR-v0", num_envs=len(chunk), autoreset_mode=AutoresetMode.SAME_STEP)
        obs, info = vec.reset(seed=chunk[0])
        d = info["domain"]
        theta = np.c_[d["mast_angle_offset_rad"] * 1e3, d["mast_height_offset_m"] * 1e3]
        ctrl = CascadeController.for_env(vec)
        ctrl.reset()
        steps = int(vec.unwrapped.episode_steps)
        rows, alive = [], np.ones(len(chunk), dtype=bool)
        for k in range(steps):
            rows.append(obs.astype(float))
            obs, _, terminated, truncated, info = vec.step(ctrl.act_batch(obs, info))
            ended = terminated | truncated
            if k < steps - 1:
                alive &= ~ended
        vec.close()
        history = np.stack(rows, axis=1)
        runs_obs += [history[i] for i in np.flatnonzero(alive)]
        runs_theta += [theta[i] for i in np.flatnonzero(alive)]
        dropped += int((~alive).sum())
    return runs_obs, runs_theta, dropped


def episode_features(obs: np.ndarray, names: list[str]) -> np.ndarray:
    """(steps, features): what a policy could compute from the history at every step."""
    signal = obs[:, [names.index(n) for n in SIGNALS]]
    s, c = obs[:, names.index("phase_sin")], obs[:, names.index("phase_cos")]
    harmonics = np.stack([np.ones_like(s), s, c, 2 * s * c, c * c - s * s], axis=1)
    products = (signal[:, :, None] * harmonics[:, None, :]).reshape(len(obs), -1)
    running = np.cumsum(products, axis=0) / np.arange(1, len(obs) + 1)[:, None]
    return np.c_[np.repeat(obs[:1], len(obs), axis=0), obs, running]


def _rows(
    xs: list[np.ndarray], thetas: list[np.ndarray], with_step: bool = False
) -> tuple[np.ndarray, np.ndarray]:
    """Every ``STRIDE``-th step of each episode: features (with the step's fraction of the
    episode appended if ``with_step``) and that episode's θ."""
    rows = [f[::STRIDE] for f in xs]
    if with_step:
        rows = [np.c_[f[::STRIDE], np.arange(0, len(f), STRIDE) / len(f)] for f in xs]
    y = [np.repeat(t[None], len(r), axis=0) for r, t in zip(rows, thetas, strict=True)]
    return np.concatenate(rows), np.concatenate(y)


def fit(xs: list[np.ndarray], thetas: list[np.ndarray]) -> tuple[np.ndarray, ...]:
    """Ridge of θ on the features of :func:`_rows`: (mean, std, weights)."""
    x, y = _rows(xs, thetas)
    mu, sd = x.mean(0), x.std(0) + 1e-9
    return mu, sd, ridge_weights((x - mu) / sd, y, RIDGE)


def predict(model: tuple[np.ndarray, ...], x: np.ndarray) -> np.ndarray:
    mu, sd, w = model
    return np.c_[(x - mu) / sd, np.ones(len(x))] @ w


def fit_mlp(xs: list[np.ndarray], thetas: list[np.ndarray], epochs: int = 12, seed: int = 0):
    """A 256 × 256 ELU network fitted by Adam (MSE) on the rows of :func:`_rows` with the step's
    fraction of the episode appended; returns ``predict(features, step) -> θ̂``."""
    try:
        import torch
    except ImportError:
        raise SystemExit("--mlp needs torch (pip install -e '.[train]')") from None
    torch.manual_seed(seed)
    n_steps = len(xs[0])
    x, y = _rows(xs, thetas, with_step=True)
    mu, sd = x.mean(0), x.std(0) + 1e-9
    xt = torch.tensor((x - mu) / sd, dtype=torch.float32)
    yt = torch.tensor(y, dtype=torch.float32)
    net = torch.nn.Sequential(
        torch.nn.Linear(x.shape[1], 256),
        torch.nn.ELU(),
        torch.nn.Linear(256, 256),
        torch.nn.ELU(),
        torch.nn.Linear(256, y.shape[1]),
    )
    opt = torch.optim.Adam(net.parameters(), lr=1e-3)
    gen = torch.Generator().manual_seed(seed)
    for _ in range(epochs):
        for b in torch.randperm(len(xt), generator=gen).split(512):
            loss = ((net(xt[b]) - yt[b]) ** 2).mean()
            opt.zero_grad()
            loss.backward()
            opt.step()

    def predict_mlp(features: np.ndarray, step: int) -> np.ndarray:
        z = np.c_[features, np.full(len(features), step / n_steps)]
        with torch.no_grad():
            return net(torch.tensor((z - mu) / sd, dtype=torch.float32)).numpy()

    return predict_mlp


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--fit-seeds", default="0-199", help="training seeds the ridge is fitted on"
    )
    parser.add_argument("--seeds", default="5000-5019", help="validation seeds it is scored on")
    parser.add_argument(
        "--backend",
        choices=("pybullet", "batched"),
        default="pybullet",
        help="where the training episodes are recorded (validation: always PyBullet)",
    )
    parser.add_argument("--mlp", action="store_true", help="also fit an MLP (needs torch)")
    args = parser.parse_args(argv)
    fit_seeds, seeds = _seeds(args.fit_seeds, "--fit-seeds"), _seeds(args.seeds)
    if set(fit_seeds) & set(seeds):
        raise SystemExit("--fit-seeds and --seeds must be disjoint")
    env = gym.make("UCPR-v0")
    names = list(env.unwrapped.observation_names)
    dropped = 0
    if args.backend == "batched":
        fit_obs, fit_theta, dropped = record_batched(fit_seeds)
    else:
        fit_obs, fit_theta = [], []
        for s in fit_seeds:
            obs, theta, _ = record(env, s, estimate=False)  # fits read no estimate
            fit_obs.append(obs)
            fit_theta.append(theta)
    runs = [record(env, s) for s in seeds]
    env.close()
    xs = [episode_features(o, names) for o in [*fit_obs, *(o for o, _, _ in runs)]]
    thetas = [*fit_theta, *(t for _, t, _ in runs)]
    n = len(fit_obs)
    model = fit(xs[:n], thetas[:n])
    truth = np.array(thetas[n:])
    scripted = [e for _, _, e in runs]
    predictors = [
        ("least squares", lambda at, k: np.array([e[min(k, len(e) - 1)] for e in scripted])),
        ("ridge", lambda at, k: predict(model, at)),
    ]
    if args.mlp:
        predictors.append(("MLP", fit_mlp(xs[:n], thetas[:n])))
    print(
        f"fitted on {n} episodes of seeds {fit_seeds[0]}-{fit_seeds[-1]} ({args.backend}; "
        f"{dropped} terminated early, left out), scored on {seeds[0]}-{seeds[-1]} (PyBullet)"
    )
    print(
        "| step | "
        + " | ".join(f"{t} [{'mrad' if 'angle' in t else 'mm'}]" for t in THETA_NAMES)
        + " |"
    )
    print("|---|" + "---|" * len(THETA_NAMES))
    print("| spread of θ (std) | " + " | ".join(f"{v:.2f}" for v in truth.std(0)) + " |")
    for label, predictor in predictors:
        for k in REPORT_STEPS:
            at = np.array([x[min(k, len(x) - 1)] for x in xs[n:]])
            rms = np.sqrt(np.mean((predictor(at, k) - truth) ** 2, axis=0))
            cells = " | ".join(f"{v:.2f}" for v in rms)
            print(f"| {label} θ̂ error at step {k} ({k / 50:g} s) | {cells} |")


if __name__ == "__main__":
    main()
