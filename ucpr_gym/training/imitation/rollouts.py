"""Expert rollouts for imitation: run episodes and label every state with the expert's action.

Behaviour cloning lets the expert drive; DAgger lets the policy drive and still asks the expert.
:func:`save_rollouts` / :func:`load_rollouts` keep an expert's episodes in an ``.npz`` file, so
that several training seeds can share one set of expert data.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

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

    ``driver`` (observation → action) steps the env instead of the expert (DAgger); the
    expert is still asked at every step, so a stateful expert (a planner that holds its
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
    obs_l, act_l, ep_l, rew_l, returns, successes = [], [], [], [], [], []
    start = 0
    for i, seed in enumerate(progress(seeds, shown or "", "episode", shown is not None)):
        opts = None if options is None else options[i]
        obs, info = env.reset(seed=int(seed), options=opts)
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
