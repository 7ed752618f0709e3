"""``UCPR-v0`` as a native Gymnasium ``VectorEnv``: N robots stepped at once in numpy.

``gymnasium.make_vec("UCPR-v0", num_envs=N)`` returns :class:`UcprTrackingVectorEnv`.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from ucpr_gym.batched.physics import BatchedUcpr
from ucpr_gym.checks import check_memory_count
from ucpr_gym.envs import episode
from ucpr_gym.envs.arguments import check_render_mode
from ucpr_gym.envs.randomization import VectorRandomization
from ucpr_gym.envs.tracking.env import UcprTrackingEnv
from ucpr_gym.envs.tracking.vector_episodes import TrackingEpisodes
from ucpr_gym.envs.vector_autoreset import start_autoreset
from ucpr_gym.envs.vector_infos import add_batch
from ucpr_gym.settings import RenderParams, SensorParams
from ucpr_gym.sim import UcprSim

__all__ = ["SUB_ENV_BYTES", "UcprTrackingVectorEnv", "check_actions", "check_num_envs"]

#: Memory per sub-env (measured: 65 kB at num_envs=2000, 136 kB at 200, after reset and steps).
SUB_ENV_BYTES = 160_000


def check_num_envs(num_envs: object) -> int:
    """``num_envs`` as an int if it is an integer ≥ 1 (not a bool)."""
    ok = isinstance(num_envs, (int, np.integer)) and not isinstance(num_envs, bool)
    if not ok or num_envs < 1:
        raise ValueError(f"num_envs must be an int >= 1, got {num_envs!r}")
    return int(num_envs)


def check_max_episode_steps(value: object) -> int | None:
    """None or -1 (no limit) or an int ≥ 1, as ``gymnasium.make`` takes it."""
    if value is None or (isinstance(value, (int, np.integer)) and value == -1):
        return None
    ok = isinstance(value, (int, np.integer)) and not isinstance(value, bool)
    if not ok or value < 1:
        raise ValueError(f"max_episode_steps must be None, -1 or an int >= 1, got {value!r}")
    return int(value)


def check_actions(actions: object, shape: tuple[int, ...]) -> np.ndarray:
    """Actions of ``shape`` (N, A) as float64 clipped to ±1; raises (stepping nothing) on a
    bad one."""
    a = np.asarray(actions)
    if a.shape != shape:
        raise ValueError(f"actions must have shape {shape}, got {a.shape}")
    if not (np.issubdtype(a.dtype, np.floating) or np.issubdtype(a.dtype, np.integer)):
        raise ValueError(f"actions must be real numbers, got dtype {a.dtype}")
    a = a.astype(np.float64)
    finite = np.isfinite(a)
    if not finite.all():
        i = int(np.flatnonzero(~finite.all(axis=1))[0])
        raise ValueError(f"actions of sub-env {i} must be finite, got {a[i].tolist()}")
    return np.clip(a, -1.0, 1.0)


class UcprTrackingVectorEnv(VectorRandomization, VectorEnv):
    """``UCPR-v0`` for N robots at once, equal to N ``gymnasium.make("UCPR-v0")`` envs.

    ## Description
    The task of :class:`~ucpr_gym.envs.tracking.env.UcprTrackingEnv` (see its specification for
    the action, observation, rewards, starting state and episode end), with the physics of
    :class:`~ucpr_gym.batched.physics.BatchedUcpr` (numpy, no pybullet) for all sub-envs at
    once. The observation, reward and termination are the single env's own task functions
    (:class:`~ucpr_gym.envs.tracking.task.TrackingTask`) called on the batch. Sub-env ``i``
    reset with seed ``s`` and driven by an action sequence gives the episode
    ``gymnasium.make("UCPR-v0")`` gives after ``reset(seed=s)``: the same domain draws and
    sensor noise (each sub-env has its own ``np_random``, made and drawn from as the single
    env's), the same termination and truncation steps, observations and rewards equal to
    rounding (``tests/envs/test_vector_tracking.py``).

    ## Spaces
    ``single_observation_space`` and ``single_action_space`` are the single env's;
    ``observation_space`` / ``action_space`` their batches (N, ·). ``step`` takes actions
    (N, 3) of a real dtype; NaN/inf or a wrong shape raise ``ValueError`` naming the sub-env
    and no sub-env is stepped. Finite out-of-range actions are clipped as by the single env.

    ## Autoreset
    ``autoreset_mode`` (default ``AutoresetMode.NEXT_STEP``, Gymnasium's; also in
    ``metadata["autoreset_mode"]``) as ``SyncVectorEnv(..., autoreset_mode=...)`` of the single
    env (:mod:`ucpr_gym.envs.vector_autoreset`): ``NEXT_STEP`` returns an ended episode's last
    observation and resets that sub-env at the next ``step`` (reward 0, its action ignored);
    ``SAME_STEP`` resets it in the same call and puts its last observation and info in
    ``infos["final_obs"]`` / ``infos["final_info"]`` (what SB3's adapter needs);
    ``DISABLED`` resets nothing (``reset(options={"reset_mask": mask})`` restarts the ended
    ones; stepping one before raises). ``infos`` is a dict of arrays with ``_key`` masks.

    ## Arguments
    ``num_envs`` (int ≥ 1), ``autoreset_mode`` (an ``AutoresetMode`` or its value),
    ``max_episode_steps`` (as ``gymnasium.make``: truncate after that
    many steps; None or -1 for none; ``make_vec`` passes the registered 500) and every keyword
    of :class:`~ucpr_gym.envs.tracking.env.UcprTrackingEnv` with its name, default, checks and error
    messages. ``render_mode="rgb_array"`` draws sub-env 0 with the PyBullet renderer;
    ``"human"`` is not supported.

    ## Seeding
    ``reset(seed=s)`` seeds sub-env i with ``s + i``; ``reset(seed=[s_0, ..., s_{N-1}])`` one
    each (None: fresh entropy). ``reset(options=...)`` takes the single env's options (applied
    to every sub-env) and Gymnasium's ``reset_mask`` (a bool array (N,): reset only those).

    ## Version History
    - v0: initial release.
    """

    metadata = {
        "render_modes": ["rgb_array"],
        "render_fps": 50,
        "autoreset_mode": AutoresetMode.NEXT_STEP,
    }

    SETTINGS_ENV = "_template"  # the single env holding the settings (its randomization)

    def __init__(
        self,
        num_envs: int = 1,
        max_episode_steps: int | None = None,
        autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
        **kwargs: Any,
    ):
        n = check_memory_count("num_envs", check_num_envs(num_envs), SUB_ENV_BYTES)
        start_autoreset(self, autoreset_mode, n)
        limit = check_max_episode_steps(max_episode_steps)
        render_mode = check_render_mode(kwargs.get("render_mode"), ["human", "rgb_array"])
        if render_mode == "human":
            raise ValueError(
                "render_mode='human' is not supported by the vector env; use 'rgb_array' "
                "(draws sub-env 0) or the single env gymnasium.make('UCPR-v0')"
            )
        # The single env checks every keyword (same names, defaults and messages) and holds
        # the task; its simulator only renders sub-env 0.
        template = UcprTrackingEnv(**{**kwargs, "render_mode": None})
        template.close()
        self._renderer: UcprSim | None = None
        self._render_params = RenderParams(
            width_px=int(kwargs.get("width", 320)), height_px=int(kwargs.get("height", 240))
        )
        self._template = template
        self.num_envs = n
        self.render_mode = render_mode
        self.single_observation_space = template.observation_space
        self.single_action_space = template.action_space
        self.observation_space = batch_space(self.single_observation_space, n)
        self.action_space = batch_space(self.single_action_space, n)
        self.task = template.task
        self.dt = template.dt
        self.n_substeps = template.n_substeps
        self.episode_steps = template.episode_steps
        self.max_episode_steps = limit
        self.physics = BatchedUcpr(n, template.nominal, template.sim_params)
        self.episodes = TrackingEpisodes(template, n)
        self._rngs: list[np.random.Generator | None] = [None] * n
        self._started = False
        self.closed = False

    @property
    def template(self) -> UcprTrackingEnv:
        """The single env holding this vector env's settings (task, nominal robot, action
        scaling); its simulator is closed. Scripted controllers are built from it."""
        return self._template

    # --- reset -------------------------------------------------------------------------------

    def reset(
        self,
        *,
        seed: int | list[int | None] | None = None,
        options: dict[str, Any] | None = None,
    ):
        """Reset every sub-env (or those of ``options["reset_mask"]``); see the class doc."""
        self._check_open()
        n = self.num_envs
        seeds = self._seeds(seed)
        options = dict(options or {})
        mask = options.pop("reset_mask", None)
        if mask is None:
            mask = np.ones(n, dtype=bool)
        elif not (isinstance(mask, np.ndarray) and mask.dtype == np.bool_ and mask.shape == (n,)):
            raise ValueError(f"options['reset_mask'] must be a bool array of shape ({n},)")
        self.episodes.check_options(options)
        if seed is not None or not self._started:
            for i in np.flatnonzero(mask):
                if seeds[i] is not None or self._rngs[i] is None:
                    self._rngs[i] = seeding.np_random(seeds[i])[0]
        info = self._reset_envs(mask, options)
        self.autoreset.cleared(mask)
        self._started = True
        if isinstance(seed, int):
            self._np_random, self._np_random_seed = seeding.np_random(seed)
        return self._observation(), add_batch({}, info, mask, n)

    def _seeds(self, seed: int | list[int | None] | None) -> list[int | None]:
        n = self.num_envs
        if seed is None:
            return [None] * n
        if isinstance(seed, (int, np.integer)) and not isinstance(seed, bool):
            return [int(seed) + i for i in range(n)]
        if not isinstance(seed, (list, tuple)) or len(seed) != n:
            raise ValueError(f"seed must be None, an int or a list of {n} seeds, got {seed!r}")
        return list(seed)

    def _reset_envs(self, mask: np.ndarray, options: dict[str, Any]) -> dict[str, Any]:
        """Start new episodes in the sub-envs of ``mask``; returns their reset info (batch)."""
        ep = self.episodes
        idx = np.flatnonzero(mask)
        for i in idx:
            ep.start(i, self._rngs[i], options, self.physics)
        ep.settle(idx, self.physics)
        state = self.physics.state(efforts=False)
        return ep.first_readings(mask, state, self._rngs)

    # --- step --------------------------------------------------------------------------------

    def step(self, actions: np.ndarray):
        """Step every sub-env; sub-envs that end are reset as ``autoreset_mode`` says."""
        self._check_open()
        if not self._started:
            raise RuntimeError("call reset() before step()")
        a = check_actions(actions, self.action_space.shape)
        restart = self.autoreset.begin()
        ep = self.episodes
        if restart.any():  # stepped from step 0, then reset (which rewinds by the ended k)
            k_ended = ep.k[restart]
            ep.k[restart] = 0
        command = ep.commands(a)
        events = self.physics.step(command, self.n_substeps, interpolate=True)
        if not (events.finite | restart).all():
            bad = int(np.flatnonzero(~(events.finite | restart))[0])
            raise RuntimeError(f"the simulation of sub-env {bad} diverged at step {ep.k[bad]}")
        state = self.physics.state(efforts=False)  # UCPR-v0 does not use the mast efforts
        ep.sense(state)
        k = ep.k
        err = episode.tracking_error(state.p_m, ep.row("p"))
        rate = episode.tension_rate(state.tension_n, ep.prev_tension, self.dt)
        n_slack = episode.slack_count(events.slack)
        terms = self.task.reward_terms(err, events.tension_min_n, rate, n_slack, a, ep.prev_action)
        ep.slack_run = episode.next_slack_run(ep.slack_run, n_slack)
        ep.sq_err += err**2
        ep.slack_steps += n_slack > 0
        terminated = self.task.terminated(events.overload, ep.slack_run, err)
        reward, terms = self.task.reward(terms, terminated)
        own_truncated = self.task.truncated(k, terminated)
        truncated = own_truncated
        if self.max_episode_steps is not None:  # as gymnasium's TimeLimit
            truncated = own_truncated | (k >= self.max_episode_steps)
        obs = self._observation(a)
        info = ep.step_info(state, events, err, rate, n_slack, terms)
        ep.prev_action, ep.prev_tension = a, state.tension_n
        if restart.any():
            ep.k[restart] = k_ended
        step = (obs, reward.astype(np.float64), terminated, truncated, info)
        last = (lambda: ep.summary(own_truncated), terminated | own_truncated)
        return self.autoreset.end(step, restart, last, self._reset_envs, self._observation)

    def _observation(self, action: np.ndarray | None = None) -> np.ndarray:
        return self.episodes.observation(self.task, action)

    # --- rendering / closing -----------------------------------------------------------------

    def render(self) -> np.ndarray | None:
        """An (H, W, 3) image of sub-env 0 for ``render_mode="rgb_array"``."""
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode")
            return None
        self._check_open()
        st = self.physics.state()
        if self._renderer is None:
            self._renderer = UcprSim(
                self.physics.robots[0],
                self._template.sim_params,
                SensorParams.ideal(),
                render_mode="rgb_array",
                render=self._render_params,
            )
        sim = self._renderer
        try:  # pose sub-env 0's robot in the renderer's world (a pose it can hold)
            sim.reset(st.p_m[0], st.mast_angle_rad[0], st.mast_height_m[0], self.physics.robots[0])
        except ValueError:
            pass  # a slack pose: draw the last pose that could be posed
        return sim.render()

    def _check_open(self) -> None:
        if self.closed:
            raise RuntimeError("the vector env is closed; create a new one")

    def close_extras(self, **kwargs: Any) -> None:
        self._template.close()
        if self._renderer is not None:
            self._renderer.close()
