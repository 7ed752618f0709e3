"""Run policies on the same seeds (PyBullet env or batched backend), with the first episode's
step infos (and optional mp4) per policy, for ``ucpr evaluate``; the files it writes from the
results are :mod:`ucpr_gym.evaluation.reporting`'s."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ucpr_gym.durable import naming_file
from ucpr_gym.errors import CliError
from ucpr_gym.evaluation.loop import EvaluationResult, run_episode
from ucpr_gym.training.progress import progress as progress_bar
from ucpr_gym.training.sb3.environments import make_env_fn
from ucpr_gym.training.sb3.native_vec import BatchedEnvView

__all__ = ["BATCHED", "evaluate_policies"]

BATCHED = "batched"


def evaluate_policies(
    env_id: str,
    policies: list[Callable[[Any], Any]],
    seeds: Sequence[int],
    env_kwargs: dict[str, Any],
    video_dir: Path | None = None,
    backend: str = "pybullet",
    episode_options: Sequence[dict[str, Any] | None] | None = None,
    record: Sequence[bool] | None = None,
    progress: bool = False,
) -> tuple[list[EvaluationResult], dict[str, list[dict]]]:
    """Every policy on the same seeds; the first seed's step infos per policy for plots.

    ``episode_options`` (one per seed) are the ``reset`` options of each episode, e.g. the
    scenario-bank layout ``{"bank_index": j}`` that seed's episode replays.

    ``policies`` are factories ``env -> policy``: a scripted baseline may bind to the env it
    runs in (the mast planner reads the scene from it), so each is built on a fresh env.
    With ``video_dir`` the first episode of each policy is also written as an mp4.
    ``backend="batched"`` runs them on the env id's batched backend (one robot).
    ``record[i]`` False: no trace or video of policy ``i`` (e.g. a second training seed of a
    policy whose first seed's episode is already recorded under the same name).
    ``progress``: a tqdm bar per policy (its episodes) on stderr, when tqdm is installed.
    """
    results, traces = [], {}
    record = [True] * len(policies) if record is None else list(record)
    for factory, rec in zip(policies, record, strict=True):
        video = video_dir is not None and rec
        kwargs = {**env_kwargs, "render_mode": "rgb_array"} if video else env_kwargs
        env = BatchedEnvView(env_id, kwargs) if backend == BATCHED else make_env_fn(env_id, kwargs)
        try:
            policy = factory(env)
            episodes = []
            for k, seed in enumerate(progress_bar(seeds, policy.name, "episode", progress)):
                trace = [] if k == 0 and rec else None
                frames = [] if k == 0 and video else None
                opts = episode_options[k] if episode_options is not None else None
                episodes.append(
                    run_episode(env, policy, seed, options=opts, trace=trace, frames=frames)
                )
                if trace is not None:
                    traces[policy.name] = trace
                if frames:
                    _write_video(
                        video_dir / f"{_safe(policy.name)}.mp4",
                        frames,
                        int(round(1 / env.unwrapped.dt)),
                    )
        finally:
            env.close()
        results.append(EvaluationResult(policy.name, tuple(episodes)))
    return results, traces


def _safe(name: str) -> str:
    return "".join(c if c.isalnum() or c in "-_." else "_" for c in name)


def _write_video(path: Path, frames: list[np.ndarray], fps: int) -> None:
    try:
        import imageio.v2 as imageio  # optional: imageio
    except ImportError:
        raise CliError(
            "--video needs imageio and imageio-ffmpeg (pip install 'ucpr_gym[video]')"
        ) from None
    with naming_file(path):
        imageio.mimsave(path, frames, fps=fps, macro_block_size=1)
