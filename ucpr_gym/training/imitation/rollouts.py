"""Expert rollouts for imitation: run episodes and label every state with the expert's action.

Behaviour cloning lets the expert drive; DAgger lets the policy drive and still asks the expert.
:func:`save_rollouts` / :func:`load_rollouts` keep an expert's episodes in an ``.npz`` file, so
that several training seeds can share one set of expert data.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv

from ucpr_gym.durable import naming_file
from ucpr_gym.training.progress import progress

__all__ = ["Rollouts", "collect", "load_rollouts", "save_rollouts"]


@dataclass
class Rollouts:
    """States visited, the expert's action in each, and per-episode outcomes."""

    obs: np.ndarray
    expert_action: np.ndarray
    episode: np.ndarray  # index of the episode each sample belongs to
    reward: np.ndarray  # reward of the step taken from each observation
    returns: list[float]
    successes: list[bool]

    def first(self, n: int) -> Rollouts:
        """The first ``n`` episodes."""
        keep = self.episode < n
        return Rollouts(
            self.obs[keep],
            self.expert_action[keep],
            self.episode[keep],
            self.reward[keep],
            self.returns[:n],
            self.successes[:n],
        )


def collect(
    env: Any,
    expert: Any,
    seeds: Sequence[int],
    driver: Callable[[np.ndarray], np.ndarray] | None = None,
    options: Sequence[dict[str, Any] | None] | None = None,
    shown: str | None = None,
) -> Rollouts:
    """Run one episode per seed; label every observation with ``expert.act``.

    ``env`` is a single env (one episode after the other) or a native vector env of N
    sub-envs (the batched backend, N episodes at a time, :func:`_collect_batched`: the same
    episodes, the same result, ordered by seed), with ``expert`` built on it.
    ``driver`` (observation → action; on a vector env observations (N, …) → actions
    (N, …)) steps the env instead of the expert (DAgger); the expert is still asked at every
    step, so a stateful expert (a planner that holds its
    target) keeps its state along the driver's states. DAgger labels are only consistent when
    the expert's action is a function of what the policy observes: the ``pid`` integrator's
    action depends on its integral, which the observation holds only while the pid itself
    drives (measured on UCPR-v0: validation MSE 8e-6 after plain cloning, 0.19 after two
    DAgger rounds), so clone it with ``--dagger 0``. ``options``: the reset options of each
    episode (e.g. ``{"bank_index": j}``, a scenario-bank layout), one per seed. ``shown``:
    the name of a progress bar over the episodes on stderr (None: no bar).
    """
    if options is not None and len(options) != len(seeds):
        raise ValueError(f"options: one per seed ({len(seeds)}), got {len(options)}")
    episodes = [_Episode() for _ in seeds]
    bar = progress(range(len(seeds)), shown or "", "episode", shown is not None)
    if isinstance(env.unwrapped, VectorEnv):
        _collect_batched(env, expert, seeds, driver, options, episodes, bar)
        return _rollouts(episodes)
    for i, seed in zip(bar, seeds, strict=True):
        opts = None if options is None else options[i]
        obs, info = env.reset(seed=int(seed), options=opts)
        expert.reset()
        done, ep = False, episodes[i]
        while not done:
            label = np.asarray(expert.act(obs, info), dtype=np.float32)
            action = label if driver is None else driver(obs)
            ep.obs.append(obs)
            ep.label.append(label)
            obs, r, term, trunc, info = env.step(action)
            ep.reward.append(float(r))
            done = term or trunc
        ep.success = bool(info.get("is_success", False))
    return _rollouts(episodes)


def _collect_batched(
    venv: Any,
    expert: Any,
    seeds: Sequence[int],
    driver: Callable[[np.ndarray], np.ndarray] | None,
    options: Sequence[dict[str, Any] | None] | None,
    episodes: list[_Episode],
    bar: Iterator[int],
) -> None:
    """:func:`collect` on a native vector env of N sub-envs into ``episodes`` (one per seed),
    advancing the progress iterator ``bar`` once per ended episode.

    A sub-env takes the next episode when its last one ended: it alone is reset with that
    episode's seed and options (``reset(options={"reset_mask": …})``), then ``expert.reset``
    of its row. ``expert`` is a batch controller built on ``venv`` (``reset(mask)``,
    ``act_batch(obs, info)`` → actions (N, …), :mod:`ucpr_gym.baselines.masts`); ``driver``
    maps the observations (N, …) to actions (N, …). ``venv`` must autoreset ``NEXT_STEP``
    (Gymnasium's default): a sub-env left without an episode is let run on, reset by the
    env, and its steps are not recorded.
    """
    if not len(seeds):
        raise ValueError("collect: no seeds")
    mode = venv.metadata.get("autoreset_mode")
    if mode != AutoresetMode.NEXT_STEP:
        raise ValueError(f"collect: a vector env must autoreset NEXT_STEP, got {mode}")
    n = venv.num_envs
    slot = np.full(n, -1)  # the episode each sub-env runs (-1: none left)
    pending = 0  # the next episode to start
    obs, info = None, {}
    todo = np.ones(n, dtype=bool)  # sub-envs to give the next episode

    def restart(rows: list[int], episode: list[int]) -> None:
        """Reset sub-envs ``rows`` (one set of options) on the seeds of ``episode``."""
        nonlocal obs, info
        mask = np.zeros(n, dtype=bool)
        mask[rows] = True
        seed_list: list[int | None] = [None] * n
        for i, e in zip(rows, episode, strict=True):
            seed_list[i] = int(seeds[e])
        opts = {} if options is None else dict(options[episode[0]] or {})
        new_obs, new_info = venv.reset(seed=seed_list, options={**opts, "reset_mask": mask})
        obs = new_obs if obs is None else np.where(mask[:, None], new_obs, obs)
        info = _merge_rows(info, new_info, mask)
        expert.reset(mask)

    while True:
        start = np.flatnonzero(todo)[: len(seeds) - pending]
        slot[todo] = -1
        slot[start] = pending + np.arange(len(start))
        for group in _by_options(start, pending, options):
            restart(group, [int(slot[i]) for i in group])
        idle = np.flatnonzero(todo)[len(start) :].tolist()
        if pending == 0 and idle:  # fewer episodes than sub-envs: run episode 0, unrecorded
            restart(idle, [0] * len(idle))
        pending += len(start)
        if not (slot >= 0).any():
            break
        labels = np.asarray(expert.act_batch(obs, info), dtype=np.float32)
        actions = labels if driver is None else driver(obs)
        live = np.flatnonzero(slot >= 0)
        for i in live:
            episodes[slot[i]].obs.append(obs[i])
            episodes[slot[i]].label.append(labels[i])
        obs, reward, term, trunc, info = venv.step(actions)
        ended = term | trunc
        success = info.get("is_success", np.zeros(n, dtype=bool))
        for i in live:
            ep = episodes[slot[i]]
            ep.reward.append(float(reward[i]))
            if ended[i]:
                ep.success = bool(success[i])
                next(bar, None)
        todo = ended & (slot >= 0)
    for _ in bar:  # close the bar
        pass


@dataclass
class _Episode:
    """One episode's observations, expert labels and rewards, step by step, and its outcome."""

    obs: list[np.ndarray] = field(default_factory=list)
    label: list[np.ndarray] = field(default_factory=list)
    reward: list[float] = field(default_factory=list)
    success: bool = False


def _rollouts(episodes: Sequence[_Episode]) -> Rollouts:
    """The episodes, in their order, as one :class:`Rollouts`."""
    return Rollouts(
        np.asarray([o for e in episodes for o in e.obs], np.float32),
        np.asarray([a for e in episodes for a in e.label], np.float32),
        np.concatenate([np.full(len(e.obs), i) for i, e in enumerate(episodes)]),
        np.asarray([r for e in episodes for r in e.reward]),
        [float(sum(e.reward, 0.0)) for e in episodes],
        [e.success for e in episodes],
    )


def _by_options(rows: np.ndarray, first: int, options: Sequence[Any] | None) -> list[list[int]]:
    """``rows`` (taking episodes ``first``, ``first + 1``, …) grouped by equal reset options,
    so that each group is one reset call."""
    if options is None:
        return [rows.tolist()] if len(rows) else []
    groups: dict[str, list[int]] = {}
    for j, i in enumerate(rows.tolist()):
        groups.setdefault(json.dumps(options[first + j], sort_keys=True), []).append(i)
    return list(groups.values())


def _merge_rows(info: dict[str, Any], new: dict[str, Any], mask: np.ndarray) -> dict[str, Any]:
    """``info`` (a batched info) with the top-level array entries of ``new`` on the rows of
    ``mask`` (the rows just reset; the others keep their step's entries)."""
    out = dict(info)
    for key, value in new.items():
        if key.startswith("_") or not isinstance(value, np.ndarray):
            continue
        old = out.get(key)
        if isinstance(old, np.ndarray) and old.shape == value.shape:
            merged = old.copy()
            merged[mask] = value[mask]
            out[key] = merged
        else:
            out[key] = value
    return out


def save_rollouts(path: Path, data: Rollouts, meta: dict[str, Any]) -> None:
    """Write ``data`` and ``meta`` (JSON-serialisable: env id, kwargs, expert, seeds…) to
    ``path`` (compressed ``.npz``); a write error names it."""
    with naming_file(path):
        _savez(path, data, meta)


def _savez(path: Path, data: Rollouts, meta: dict[str, Any]) -> None:
    np.savez_compressed(
        path,
        obs=data.obs,
        expert_action=data.expert_action,
        episode=data.episode,
        reward=data.reward,
        returns=np.asarray(data.returns, dtype=float),
        successes=np.asarray(data.successes, dtype=bool),
        meta=np.array(json.dumps(meta, sort_keys=True)),
    )


def load_rollouts(path: Path) -> tuple[Rollouts, dict[str, Any]]:
    """Read a file of :func:`save_rollouts`; ``ValueError`` naming it if it is not one."""
    keys = ("obs", "expert_action", "episode", "reward", "returns", "successes", "meta")
    try:
        with open(path, "rb") as fh:  # np.load calls any other file "pickled data"
            if fh.read(4) != b"PK\x03\x04":
                raise ValueError("not an .npz archive")
        with np.load(path, allow_pickle=False) as f:
            arrays = {k: f[k] for k in keys}
        meta = json.loads(str(arrays.pop("meta")))
    except (OSError, KeyError, ValueError) as err:
        raise ValueError(f"{path} is not an expert-rollouts file ({err})") from None
    n = len(arrays["obs"])
    if not (
        len(arrays["expert_action"]) == len(arrays["episode"]) == len(arrays["reward"]) == n
        and len(arrays["returns"]) == len(arrays["successes"])
        and (n == 0 or int(arrays["episode"].max()) + 1 == len(arrays["returns"]))
        and isinstance(meta, dict)
    ):
        raise ValueError(f"{path} is not an expert-rollouts file (inconsistent arrays)")
    data = Rollouts(
        arrays["obs"].astype(np.float32),
        arrays["expert_action"].astype(np.float32),
        arrays["episode"].astype(int),
        arrays["reward"].astype(float),
        [float(r) for r in arrays["returns"]],
        [bool(s) for s in arrays["successes"]],
    )
    return data, meta
