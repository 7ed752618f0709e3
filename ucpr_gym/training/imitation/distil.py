"""Behaviour cloning + DAgger from a scripted baseline into an ordinary PPO run folder.

The command line (``ucpr imitate``) and its full description are in
:mod:`ucpr_gym.training.imitation.imitate`.
"""

from __future__ import annotations

import json
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np

from ucpr_gym.baselines import canonical_baseline_name, default_expert, scripted_baselines
from ucpr_gym.errors import CliError
from ucpr_gym.masts.scenario_bank import SPLIT_PURPOSES
from ucpr_gym.seeds import HELD_OUT_SEED
from ucpr_gym.training.imitation.backends import (
    BATCHED,
    BATCHED_ENVS,
    PYBULLET,
    batchable,
    check_backend,
    default_backend,
    make_batched,
)
from ucpr_gym.training.imitation.rollouts import Rollouts, collect, load_rollouts, save_rollouts
from ucpr_gym.training.sb3.action_grid import expert_action_grid
from ucpr_gym.training.sb3.environments import make_env_fn
from ucpr_gym.training.sb3.factory import (
    check_env_id,
    default_config_path,
    load_hyperparams,
    require_extra,
)
from ucpr_gym.training.sb3.normalization import fit_obs_statistics
from ucpr_gym.training.sb3.regression import (
    discounted,
    fit_actor,
    fit_critic,
    new_fitted_run,
    reward_statistics,
    write_fitted_run,
)

__all__ = ["ACTION_GRIDS", "HELD_OUT_SEED", "VALIDATION_SHARE", "imitate"]

VALIDATION_SHARE = 0.1
#: Scenes whose plans a planner expert keeps (the train layouts are revisited many times).
EXPERT_PLAN_CACHE = 128
#: Smallest observation std the normalisation divides by (observation units, see imitate).
OBS_STD_FLOOR = 0.1
#: ``--action-grid`` choices: a continuous action, or snapped to the expert's grid.
ACTION_GRIDS = ("none", "expert")


def _expert(env: Any, name: str, batched: bool = False) -> Any:
    """The expert ``name`` built on ``env`` (``batched``: the batched backend, one row per
    sub-env), keeping the plans of :data:`EXPERT_PLAN_CACHE` scenes if it plans."""
    experts = {b.name: b for b in scripted_baselines(env)}
    name = canonical_baseline_name(name)
    if name not in experts and batched:
        raise CliError(
            f"--expert {name!r} does not run on the batched backend (it reads one env's "
            "episode); use --backend pybullet"
        )
    if name not in experts:
        raise CliError(
            f"unknown --expert {name!r} for {env.spec.id if env.spec else env}; "
            f"valid: {', '.join(experts)}"
        )
    expert = experts[name]
    if hasattr(expert, "cache_plans"):  # a planner: reuse its plan of a revisited layout
        expert.cache_plans = EXPERT_PLAN_CACHE
    return expert


def layout_options(
    env: Any, layouts: tuple[int, int] | None, seeds: range
) -> list[dict[str, Any]] | None:
    """Reset options for the episodes of ``seeds``: with ``layouts`` = (first, last), the
    episode of seed ``e`` replays layout ``first + e mod (last − first + 1)`` of the env's
    ``layout_pool`` (bank order, the order ``ucpr evaluate --split train`` uses), so
    that layouts outside that range (e.g. validation layouts) never reach training."""
    if layouts is None:
        return None
    base = env.unwrapped
    if not hasattr(base, "bank"):
        raise CliError("--layouts: this env has no scenario bank (UCPR-Masts-v1 has)")
    pool = base.layout_pool  # the layouts its resets draw from (difficulty or max_obstacles)
    first, last = layouts
    if not 0 <= first <= last < len(pool):
        raise CliError(
            f"--layouts {first}-{last}: the {base.split} split has {len(pool)} layouts at "
            f"{base.pool_name}; give FIRST-LAST within 0-{len(pool) - 1}"
        )
    n = last - first + 1
    return [{"bank_index": int(pool[first + e % n])} for e in seeds]


def _expert_data(path: Path, episodes: int, expected: dict[str, Any]) -> tuple[Rollouts, list[int]]:
    """The first ``episodes`` of a saved expert-rollouts file, checked against ``expected``
    (env, kwargs, expert, layouts); returns them and their seeds."""
    try:
        data, meta = load_rollouts(path)
    except ValueError as err:
        raise CliError(f"--expert-data: {err}") from None
    for key, want in json.loads(json.dumps(expected)).items():  # as the file stores them
        if meta.get(key) != want:
            raise CliError(
                f"--expert-data {path}: recorded {key}={meta.get(key)!r}, this run has {want!r}"
            )
    if len(data.returns) < episodes:
        raise CliError(
            f"--expert-data {path} has {len(data.returns)} episodes, --episodes asks {episodes}"
        )
    return data.first(episodes), [int(s) for s in meta["seeds"][:episodes]]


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
    layouts: tuple[int, int] | None = None,
    expert_data: Path | None = None,
    obs_std_floor: float = OBS_STD_FLOOR,
    action_grid: str = "none",
    progress: bool = False,
    backend: str | None = None,
    num_envs: int = BATCHED_ENVS,
) -> Path:
    """Behaviour cloning + DAgger from a scripted baseline; returns the run folder.

    ``layouts``: (first, last) train layouts the episodes replay (:func:`layout_options`);
    ``expert_data``: an ``expert_rollouts.npz`` of an earlier run with the same env, kwargs,
    expert and layouts, whose first ``episodes`` replace the expert's episodes (shared
    between training seeds); a run that collects them writes that file; ``obs_std_floor``:
    the smallest observation std the normalisation divides by (module docstring of
    :mod:`ucpr_gym.training.imitation.imitate`); ``action_grid``: ``"expert"`` snaps the policy's
    action to the grid the expert's actions lie on (:mod:`ucpr_gym.training.sb3.action_grid`),
    in the DAgger rounds and, recorded in ``config.yml``, wherever the run is evaluated;
    ``"none"`` (default) leaves it continuous; ``progress``: a progress bar over the episodes
    of each collection (the expert's, each DAgger round's) on stderr; ``backend``: where the
    episodes run (:mod:`~ucpr_gym.training.imitation.backends`; None: ``batched`` where the
    id and the expert have one, else ``pybullet``), ``num_envs`` sub-envs at a time on
    ``batched`` (the same episodes as on ``pybullet``)."""
    check_env_id(env_id)
    chosen = backend is not None
    backend = check_backend(env_id, backend or default_backend(env_id))
    require_extra(("stable_baselines3", "torch"))
    from stable_baselines3.common.vec_env import (
        DummyVecEnv,
        VecNormalize,
    )  # optional: stable_baselines3

    for name, value in (
        ("episodes", episodes),
        ("dagger_episodes", dagger_episodes),
        ("epochs", epochs),
        ("num_envs", num_envs),
    ):
        if value <= 0:
            raise CliError(f"--{name.replace('_', '-')} must be > 0, got {value}")
    if dagger_rounds < 0:
        raise CliError(f"--dagger must be >= 0, got {dagger_rounds}")
    if action_grid not in ACTION_GRIDS:
        raise CliError(
            f"--action-grid must be one of {', '.join(ACTION_GRIDS)}, got {action_grid!r}"
        )
    n_total = episodes + dagger_rounds * dagger_episodes
    if seed < 0 or seed + n_total > HELD_OUT_SEED:
        raise CliError(
            f"episode seeds {seed}…{seed + n_total - 1} must lie in 0…{HELD_OUT_SEED - 1} "
            f"(held-out evaluation seeds start at {HELD_OUT_SEED})"
        )
    config = Path(config) if config is not None else default_config_path("ppo", env_id)
    raw, hyper = load_hyperparams(config, "ppo", env_id)
    kwargs = {**hyper.pop("env_kwargs", {}), **(env_kwargs or {})}
    split = kwargs.get("split", "train")
    if split != "train":
        purpose = SPLIT_PURPOSES.get(split) if isinstance(split, str) else None
        why = f"splits: {', '.join(SPLIT_PURPOSES)}"
        why = f"the {split} split is for {purpose}" if purpose else why
        raise CliError(
            f"env kwarg split={split!r}: imitation learns from the train layouts only ({why})"
        )
    if hyper.pop("residual_on", None) is not None:
        raise CliError(
            f"{config}: residual_on configs cannot be imitated (the expert is the whole action)"
        )
    if int(hyper.pop("frame_stack", None) or 1) != 1:
        raise CliError(
            f"{config}: frame_stack configs cannot be imitated (the clone is fitted on single "
            "observations); distil a history policy with `ucpr oracle-student` or train it "
            "with `ucpr train`"
        )
    for key in ("asymmetric_critic", "randomization_curriculum"):
        if hyper.pop(key, None):
            raise CliError(f"{config}: {key} configs cannot be imitated (it shapes RL training)")
    normalize = hyper.pop("normalize", False)
    norm_kwargs = normalize if isinstance(normalize, dict) else {}
    for key in ("n_timesteps", "n_envs"):
        hyper.pop(key, None)
    policy_name = hyper.pop("policy", "MlpPolicy")

    env = make_env_fn(env_id, kwargs)
    staged = batched = None
    try:
        expert = _expert(env, expert_name or default_expert(env))
        gather: Any = partial(collect, env, expert)
        rows_b = max(episodes if expert_data is None else 0, dagger_episodes * (dagger_rounds > 0))
        if backend == BATCHED and not (chosen or batchable(env_id, expert.name)):
            backend = PYBULLET  # the default, for an expert that reads one env's episode
        if backend == BATCHED and rows_b > 0:
            batched = make_batched(env_id, kwargs, min(num_envs, rows_b))
            gather = partial(collect, batched, _expert(batched, expert.name, True))
        grid = expert_action_grid(expert) if action_grid == "expert" else None
        if action_grid == "expert" and grid is None:
            raise CliError(
                f"--action-grid expert: the actions of expert {expert.name!r} lie on no grid "
                "(only mast_route's do)"
            )
        layout_options(env, layouts, range(0))  # bad --layouts: refused before any work
        recorded = {
            "env": env_id,
            "env_kwargs": kwargs,
            "expert": expert.name,
            "layouts": list(layouts) if layouts is not None else None,
        }
        if expert_data is not None:
            data, expert_seeds = _expert_data(Path(expert_data), episodes, recorded)
        venv = DummyVecEnv([lambda: make_env_fn(env_id, kwargs)])
        # Built in a hidden folder, published as bc/<env>_<k> once everything is written.
        model, staged = new_fitted_run(
            config, policy_name, venv, seed, hyper, Path(log_folder) / "bc", env_id
        )
        run = staged.path

        next_seed = seed
        if expert_data is None:
            expert_seeds = list(range(next_seed, next_seed + episodes))
            data = gather(
                expert_seeds,
                options=layout_options(env, layouts, expert_seeds),
                shown="expert" if progress else None,
            )
            save_rollouts(run / "expert_rollouts.npz", data, {**recorded, "seeds": expert_seeds})
        next_seed += episodes
        norm = VecNormalize(
            venv, training=False, **{"norm_obs": True, "norm_reward": True, **norm_kwargs}
        )
        norm.norm_reward = bool(normalize) and norm.norm_reward
        if normalize:
            fit_obs_statistics(norm, data.obs, obs_std_floor)

        def normalized(obs: np.ndarray) -> np.ndarray:
            return norm.normalize_obs(obs).astype(np.float32) if normalize else obs

        def drive(obs: np.ndarray) -> np.ndarray:
            action = model.predict(normalized(obs), deterministic=True)[0]
            return action if grid is None else grid.snap(action)

        def driver(obs: np.ndarray) -> np.ndarray:
            """The policy's action of one observation, or of each row of a batch (N, …) one
            by one: a batched forward pass rounds differently (1e-7), which moved where the
            policy's failing episodes ended, so the backends' DAgger rounds differed."""
            obs = np.asarray(obs)
            if obs.ndim == 1:
                return drive(obs)
            return np.stack([drive(o) for o in obs])

        rows = []
        all_obs, all_act, all_ep, all_rew = (
            data.obs,
            data.expert_action,
            data.episode,
            data.reward,
        )
        for round_k in range(dagger_rounds + 1):
            if round_k > 0:
                seeds_k = range(next_seed, next_seed + dagger_episodes)
                data = gather(
                    seeds_k,
                    driver=driver,
                    options=layout_options(env, layouts, seeds_k),
                    shown=f"DAgger {round_k}" if progress else None,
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
        if normalize:
            norm.training = True  # so that `ucpr train --resume` keeps updating it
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
            "layouts": list(layouts) if layouts is not None else None,
            "expert_data": str(expert_data) if expert_data is not None else None,
            "obs_std_floor": obs_std_floor,
            "action_grid": grid.to_config() if grid is not None else None,
            "expert_seeds": [min(expert_seeds), max(expert_seeds)],
            "backend": backend,
            "num_envs": num_envs if backend == BATCHED else None,
            "hyperparams": raw,
        }
        write_fitted_run(
            run,
            model,
            norm if normalize else None,
            rows,
            resolved,
            command or "ucpr_gym.training.imitation.imitate.imitate(...)",
            staged.started_s,
        )
        venv.close()
        run = staged.publish()
    except BaseException as exc:
        if staged is not None:
            staged.discard_after(exc)  # an OSError about one of its files: named as the user's
        raise
    finally:
        env.close()
        if batched is not None:
            batched.close()
    return run
