"""An SB3 ``VecEnv`` over any Gymnasium ``VectorEnv`` with same-step autoreset.

Stable-Baselines3 does not accept a Gymnasium ``VectorEnv``. :class:`SB3VecEnvAdapter` maps
one onto SB3's API so that a batched environment (``gymnasium.make_vec(id, num_envs=N,
autoreset_mode=AUTORESET_MODE)``)
trains under ``VecNormalize``, ``VecMonitor`` and ``EvalCallback`` exactly like a
``DummyVecEnv`` of the same single envs:

- ``reset()`` uses the seeds of :meth:`seed` once (sub-env i gets ``seed + i``, as SB3's own
  VecEnvs do) and the options of ``set_options`` (one dict shared by every sub-env: a Gymnasium
  ``VectorEnv`` takes a single ``options`` mapping).
- ``step_wait()`` returns ``(obs, rewards float32, dones = terminated | truncated, infos)``
  with one dict per sub-env: the step's own info (for an ended sub-env, Gymnasium's
  ``final_info`` row) plus ``TimeLimit.truncated = truncated and not terminated`` and, on done,
  ``terminal_observation`` (Gymnasium's ``final_obs`` row). The returned observation of an
  ended sub-env is the first one of its next episode, and that reset's info goes to
  ``reset_infos``. ``is_success`` and ``episode`` keys pass through, so SB3's success-rate and
  episode logging work.

The vector env must declare ``metadata["autoreset_mode"] = AutoresetMode.SAME_STEP``
(:data:`AUTORESET_MODE`, the mode whose returned observation is the one SB3 expects after a
done); the native vector envs default to Gymnasium's ``NEXT_STEP`` and take it as the
``make_vec`` keyword ``autoreset_mode``.

Importing this module imports stable-baselines3 (the ``train`` extra); nothing in the core
package imports it.
"""

from __future__ import annotations

import functools
import warnings
from collections.abc import Callable, Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv

try:
    from stable_baselines3.common.vec_env.base_vec_env import (
        VecEnv,
        VecEnvObs,
        VecEnvStepReturn,
    )
    from stable_baselines3.common.vec_env.vec_monitor import VecMonitor
except ImportError as exc:  # pragma: no cover - exercised only without the extra
    raise ImportError(
        "ucpr_gym.integrations.sb3.adapter needs stable-baselines3 (pip install 'ucpr_gym[train]')"
    ) from exc

from ucpr_gym.integrations.sb3.sub_envs import SubEnvAccess
from ucpr_gym.integrations.sb3.unbatch import FINAL_KEYS, copy_obs, unbatch_info

__all__ = ["AUTORESET_MODE", "NativeVecEnv", "SB3VecEnvAdapter", "make_batched", "unbatch_info"]

AUTORESET_MODE = AutoresetMode.SAME_STEP
"""The autoreset mode :class:`SB3VecEnvAdapter` needs of its vector env."""


def make_batched(env_id: str, num_envs: int, **kwargs: Any) -> VectorEnv:
    """``gymnasium.make_vec(env_id, num_envs, vectorization_mode="vector_entry_point",
    autoreset_mode=AUTORESET_MODE, **kwargs)``: the batched env in the mode the adapter needs.

    A vector env that takes no ``autoreset_mode`` keyword (another package's) is made without
    it; :class:`SB3VecEnvAdapter` then checks the mode it declares.
    """
    make = functools.partial(
        gym.make_vec, env_id, num_envs=num_envs, vectorization_mode="vector_entry_point"
    )
    try:
        return make(autoreset_mode=AUTORESET_MODE, **kwargs)
    except TypeError as exc:
        if "unexpected keyword argument 'autoreset_mode'" not in str(exc):
            raise
    return make(**kwargs)


class SB3VecEnvAdapter(SubEnvAccess, VecEnv):
    """An SB3 ``VecEnv`` stepping a Gymnasium ``VectorEnv`` with same-step autoreset.

    Args:
        venv: the vector env, e.g. ``gymnasium.make_vec("UCPR-v0", num_envs=256,
            autoreset_mode=AUTORESET_MODE)`` or a
            ``SyncVectorEnv(..., autoreset_mode=AutoresetMode.SAME_STEP)``.

    ``get_attr`` / ``set_attr`` / ``env_method`` / ``env_is_wrapped`` act on each sub-env of a
    ``SyncVectorEnv``; on other vector envs with Gymnasium's ``get_attr``/``set_attr``/``call``
    (``AsyncVectorEnv``) they go through those (``env_method`` then needs every index); on a
    batched env without per-sub-env objects they act on the vector env itself, whose attributes
    all sub-envs share. ``get_images`` returns what the vector env's ``render()`` draws (every
    sub-env of a ``SyncVectorEnv``; sub-env 0 only of a batched env that draws one).
    """

    def __init__(self, venv: VectorEnv):
        if not isinstance(venv, VectorEnv):
            raise ValueError(
                f"venv must be a gymnasium.vector.VectorEnv, got {type(venv).__name__}"
            )
        mode = venv.metadata.get("autoreset_mode", AutoresetMode.NEXT_STEP)
        if mode not in (AUTORESET_MODE, AUTORESET_MODE.value):
            raise ValueError(
                f"venv autoreset_mode is {mode!r}; SB3VecEnvAdapter needs "
                "AutoresetMode.SAME_STEP (e.g. gymnasium.make_vec(id, num_envs, "
                "autoreset_mode=AutoresetMode.SAME_STEP) or SyncVectorEnv(..., "
                "autoreset_mode=AutoresetMode.SAME_STEP))"
            )
        self.venv = venv
        self._base = venv.unwrapped
        self._actions: Any = None
        self._was_reset = False
        self._closed = False
        super().__init__(venv.num_envs, venv.single_observation_space, venv.single_action_space)

    # -- reset / step -------------------------------------------------------------------
    def _pending_seed(self) -> int | list[int | None] | None:
        seeds = list(self._seeds)
        if all(s is None for s in seeds):
            return None
        if all(s is not None for s in seeds) and seeds == list(
            range(seeds[0], seeds[0] + self.num_envs)
        ):
            return int(seeds[0])
        return seeds

    def _pending_options(self) -> dict[str, Any] | None:
        opts = [o for o in self._options]
        if not any(opts):
            return None
        if any(o != opts[0] for o in opts[1:]):
            raise ValueError(
                "per-sub-env reset options differ; a Gymnasium VectorEnv takes one options "
                "dict for all sub-envs (pass one dict to set_options)"
            )
        return dict(opts[0])

    def reset(self) -> VecEnvObs:
        """Reset every sub-env with the pending seeds and options (used once, as in SB3)."""
        self._check_open()
        options = self._pending_options()
        obs, infos = self.venv.reset(seed=self._pending_seed(), options=options)
        self.reset_infos = unbatch_info(infos, self.num_envs)
        self._seeds = [None for _ in range(self.num_envs)]
        self._options = [{} for _ in range(self.num_envs)]
        self._was_reset = True
        self._actions = None
        return copy_obs(obs)

    def step_async(self, actions: np.ndarray) -> None:
        """Store the actions of every sub-env; shape ``(num_envs, *single action shape)``."""
        self._check_open()
        if not self._was_reset:
            raise RuntimeError("reset() must be called before step_async()")
        actions = np.asarray(actions)
        expected = self.venv.action_space.shape
        if expected is not None and actions.shape != tuple(expected):
            raise ValueError(
                f"actions must have shape {tuple(expected)} (num_envs={self.num_envs}), "
                f"got {actions.shape}"
            )
        self._actions = actions

    def step_wait(self) -> VecEnvStepReturn:
        """Step the vector env with the stored actions; see the module docstring."""
        self._check_open()
        if self._actions is None:
            raise RuntimeError("step_wait() called without a pending step_async()")
        actions, self._actions = self._actions, None
        obs, rewards, terminated, truncated, infos = self.venv.step(actions)
        n = self.num_envs
        terminated = np.asarray(terminated, dtype=bool)
        truncated = np.asarray(truncated, dtype=bool)
        dones = terminated | truncated
        step_infos = unbatch_info({k: v for k, v in infos.items() if k not in FINAL_KEYS}, n)
        if dones.any():
            ended = np.flatnonzero(dones).tolist()
            final_mask = np.asarray(infos.get("_final_obs", np.zeros(n, bool)), dtype=bool)
            missing = [i for i in ended if not final_mask[i]]
            if missing:
                raise RuntimeError(
                    f"sub-env {missing[0]} ended without infos['final_obs']; "
                    "is the vector env's autoreset mode really SAME_STEP?"
                )
            finals = unbatch_info(infos["final_info"], n) if "final_info" in infos else None
            for i in ended:
                reset_info = step_infos[i]
                info = finals[i] if finals is not None else {}
                if "episode" in reset_info:  # from a vector RecordEpisodeStatistics
                    info["episode"] = reset_info.pop("episode")
                info["terminal_observation"] = copy_obs(infos["final_obs"][i])
                self.reset_infos[i] = reset_info
                step_infos[i] = info
        for i, info in enumerate(step_infos):
            info["TimeLimit.truncated"] = bool(truncated[i] and not terminated[i])
        return (
            copy_obs(obs),
            np.asarray(rewards, dtype=np.float32).copy(),
            dones,
            step_infos,
        )

    def close(self) -> None:
        if not self._closed:
            self.venv.close()
            self._closed = True

    def _check_open(self) -> None:
        if self._closed:
            raise RuntimeError("the VecEnv is closed")

    # -- rendering ----------------------------------------------------------------------
    def get_images(self) -> Sequence[np.ndarray | None]:
        """The frames the vector env's ``render()`` returns (needs ``render_mode="rgb_array"``)."""
        if self.render_mode != "rgb_array":
            warnings.warn(
                f"The render mode is {self.render_mode}, but this method assumes it is "
                "`rgb_array` to obtain images.",
                stacklevel=2,
            )
            return [None for _ in range(self.num_envs)]
        frames = self.venv.render()
        if frames is None:
            return [None for _ in range(self.num_envs)]
        if isinstance(frames, np.ndarray) and frames.ndim == 3:
            return [frames]
        return list(frames)

    def seed(self, seed: int | None = None) -> Sequence[int | None]:
        """Seeds ``seed … seed + num_envs − 1`` for the next :meth:`reset` (SB3 semantics)."""
        if seed is not None and (isinstance(seed, bool) or not isinstance(seed, (int, np.integer))):
            raise ValueError(f"seed must be an int or None, got {seed!r}")
        return super().seed(None if seed is None else int(seed))

    def __repr__(self) -> str:
        return f"SB3VecEnvAdapter({self.venv!r})"


class NativeVecEnv(VecMonitor):
    """A ``vec_env_cls`` that swaps SB3-made single envs for their id's batched backend.

    For code that builds VecEnvs through SB3's ``make_vec_env(..., vec_env_cls=...)``, e.g.
    rl-zoo3 (``ExperimentManager.default_vec_env_cls = NativeVecEnv``): calls ``env_fns[0]()``
    once to read its ``spec`` (the id and the kwargs it was made with), closes it, and steps
    ``SB3VecEnvAdapter(make_batched(id, len(env_fns), **kwargs))`` under this ``VecMonitor``. The
    single-env wrappers the functions would apply (``Monitor``, rl-zoo3's ``env_wrapper``) are
    not: VecMonitor takes Monitor's place (without a CSV file); use VecEnv wrappers (rl-zoo3's
    ``vec_env_wrapper``) for the rest.
    """

    def __init__(self, env_fns: Sequence[Callable[[], gym.Env]], **_: Any):
        if len(env_fns) == 0:
            raise ValueError("env_fns is empty; expected at least one env function")
        probe = env_fns[0]()
        spec = probe.spec
        probe.close()
        if spec is None or gym.spec(spec.id).vector_entry_point is None:
            name = None if spec is None else spec.id
            raise ValueError(f"env id {name!r} has no vector_entry_point (no batched backend)")
        limit = -1 if spec.max_episode_steps is None else spec.max_episode_steps
        venv = make_batched(
            spec.id,
            len(env_fns),
            max_episode_steps=limit,  # the TimeLimit the functions applied (-1: none)
            **spec.kwargs,
        )
        super().__init__(SB3VecEnvAdapter(venv))
