"""``UCPR-Masts-v0`` as a native Gymnasium ``VectorEnv`` (batched physics with moving masts).

The physics of all sub-envs is one :class:`~ucpr_gym.batched.physics.BatchedUcpr` (numpy
path: the masts move); observation, reward and episode end are the single env's
:class:`~ucpr_gym.envs.masts.task_v0.MastsTask` functions on the batch. Three parts stay per
sub-env, as the single env runs them: the scenario generator at reset (0.2–0.5 s each on a
quiet machine, the bound on this env's throughput), the winch feedforward with moving masts
(:class:`~ucpr_gym.envs.masts.feedforward.MastFeedforward`, with its own set-point shadow) and
the analytic cable-obstacle clearance (:func:`ucpr_gym.geometry.segment_distances`).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from ucpr_gym.batched.physics import BatchedUcpr
from ucpr_gym.batched.statics import equilibrium_positions
from ucpr_gym.checks import check_memory_count
from ucpr_gym.envs import episode
from ucpr_gym.envs.arguments import check_render_mode
from ucpr_gym.envs.masts.feedforward import MastFeedforward, obstacle_features
from ucpr_gym.envs.masts.v0 import UcprMastsEnv
from ucpr_gym.envs.randomization import Randomization, VectorRandomization
from ucpr_gym.envs.tracking.vector import check_actions, check_max_episode_steps, check_num_envs
from ucpr_gym.envs.tracking.vector_episodes import sensor_sigmas
from ucpr_gym.envs.vector_autoreset import start_autoreset
from ucpr_gym.envs.vector_infos import add_batch
from ucpr_gym.geometry import segment_distances
from ucpr_gym.model.kinematics import attachment_offsets
from ucpr_gym.model.statics import equilibrium_position
from ucpr_gym.settings import SensorParams

__all__ = ["SUB_ENV_BYTES", "UcprMastsVectorEnv"]

#: Memory per sub-env (measured: 0.70 MB at num_envs=200, after reset and steps).
SUB_ENV_BYTES = 1_000_000


class UcprMastsVectorEnv(VectorRandomization, VectorEnv):
    """``UCPR-Masts-v0`` for N robots at once, equal to N ``gymnasium.make("UCPR-Masts-v0")``.

    Spaces, ``autoreset_mode`` (default ``NEXT_STEP``), seeding, ``max_episode_steps`` and bad
    input as :class:`~ucpr_gym.envs.tracking.vector.UcprTrackingVectorEnv`; every keyword of
    :class:`~ucpr_gym.envs.masts.v0.UcprMastsEnv` with its checks. ``reset(options=...)`` takes
    the single env's ``obstacles`` and ``randomization`` (applied to every sub-env) and
    ``reset_mask``. Rendering is not supported (use the single env).
    """

    metadata = {"render_modes": [], "render_fps": 50, "autoreset_mode": AutoresetMode.NEXT_STEP}
    env_id = "UCPR-Masts-v0"
    single_env_cls: type[UcprMastsEnv] = UcprMastsEnv

    SETTINGS_ENV = "env"  # the single env holding the settings (its randomization)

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
        if check_render_mode(kwargs.get("render_mode"), ["human", "rgb_array"]) is not None:
            raise ValueError(
                f"rendering is not supported by the {self.env_id} vector env; "
                f"use gymnasium.make('{self.env_id}', render_mode=...)"
            )
        env = self.single_env_cls(**kwargs)  # checks every keyword as the single env does
        env.close()
        self.env, self.task = env, env.task
        self.num_envs, self.render_mode, self.max_episode_steps = n, None, limit
        self.single_observation_space = env.observation_space
        self.single_action_space = env.action_space
        self.observation_space = batch_space(self.single_observation_space, n)
        self.action_space = batch_space(self.single_action_space, n)
        self.dt, self.n_substeps, self.episode_steps = env.dt, env.n_substeps, env.episode_steps
        self.ff = env._ff
        self.physics = BatchedUcpr(n, env.nominal, env.sim_params)
        self._feedforward = self._make_feedforward(n)
        self._rngs: list[np.random.Generator | None] = [None] * n
        self.obstacles: list[tuple] = [()] * n
        self.domains: list[Any] = [None] * n
        z = np.zeros
        self.k, self.slack_run, self.slack_steps = (z(n, dtype=np.int64) for _ in range(3))
        self.collided = z(n, dtype=bool)
        self.offset, self.masts, self.prev_masts, self.true_masts = (z((n, 6)) for _ in range(4))
        self.prev_action, self.target, self.motion = z((n, 6)), z((n, 6)), z((n, 6))
        self.prev_tension, self.clearance = z((n, 3)), np.full((n, 3), np.inf)
        self.features = z((n, env.max_obstacles, 10))
        self.meas_p, self.meas_t = z((n, 3)), z((n, 3))
        self.sigma = z((n, 4))
        self.vib = z((3, n, 3))
        self._started = False
        self.closed = False

    # --- reset -------------------------------------------------------------------------------

    def reset(self, *, seed=None, options=None):
        """Reset every sub-env (or those of ``options["reset_mask"]``)."""
        self._check_open()
        n = self.num_envs
        if seed is None:
            seeds = [None] * n
        elif isinstance(seed, (int, np.integer)) and not isinstance(seed, bool):
            seeds = [int(seed) + i for i in range(n)]
        elif isinstance(seed, (list, tuple)) and len(seed) == n:
            seeds = list(seed)
        else:
            raise ValueError(f"seed must be None, an int or a list of {n} seeds, got {seed!r}")
        options = dict(options or {})
        mask = options.pop("reset_mask", np.ones(n, dtype=bool))
        if not (isinstance(mask, np.ndarray) and mask.dtype == np.bool_ and mask.shape == (n,)):
            raise ValueError(f"options['reset_mask'] must be a bool array of shape ({n},)")
        options = self._checked_options(options)
        for i in np.flatnonzero(mask):
            if seeds[i] is not None or self._rngs[i] is None:
                self._rngs[i] = seeding.np_random(seeds[i])[0]
        info = self._reset_envs(mask, options)
        self.autoreset.cleared(mask)
        self._started = True
        return self._observation(), add_batch({}, info, mask, n)

    def _checked_options(self, options: dict[str, Any]) -> dict[str, Any]:
        keys = self.env._option_keys
        unknown = sorted(set(options) - set(keys))
        if unknown:
            raise ValueError(f"unknown reset option(s) {unknown}; valid: {list(keys)}")
        if "obstacles" in options:
            options["obstacles"] = self.env.given_obstacles(options["obstacles"])
        if "randomization" in options:
            options["randomization"] = Randomization.from_config(options["randomization"])
        return options

    def _make_feedforward(self, n: int) -> Any:
        """The winch feedforward of the N sub-envs (one :class:`MastFeedforward` each)."""
        env = self.env
        args = (env.nominal, env._ff, env._acc, env.dt, env.limits, env.sim_params.physics_dt_s)
        return [MastFeedforward(*args) for _ in range(n)]

    def _reset_feedforward(self, mask: np.ndarray) -> None:
        """The feedforward of the sub-envs of ``mask`` at the start of an episode."""
        for i in np.flatnonzero(mask):
            self._feedforward[i].reset()

    def _episode_obstacles(self, i: int, options: dict[str, Any], rng: np.random.Generator):
        """Sub-env ``i``'s layout: ``options["obstacles"]`` or the generator's (``rng``)."""
        obstacles = options.get("obstacles")
        return self.env.generator.sample(rng).obstacles if obstacles is None else obstacles

    def _reset_envs(self, mask: np.ndarray, options: dict[str, Any]) -> dict[str, Any]:
        env, ph = self.env, self.physics
        idx = np.flatnonzero(mask)
        for i in idx:
            rng = self._rngs[i]
            obstacles = self._episode_obstacles(i, options, rng)
            d = options.get("randomization", env.randomization).sample(
                env.nominal, SensorParams(), rng
            )
            self.obstacles[i], self.domains[i] = obstacles, d
            self.offset[i] = np.concatenate([d.mast_angle_offset_rad, d.mast_height_offset_m])
            ph.place_masts(i, d.robot, d.mast_angle_offset_rad, d.mast_height_offset_m)
            self.features[i] = obstacle_features(obstacles, env.max_obstacles)
            self.sigma[i] = sensor_sigmas(d.sensors)
            self.vib[:, i] = d.vibration_amplitude_m, d.vibration_freq_hz, d.vibration_phase_rad
        self._reset_feedforward(mask)
        command, guess = self.ff.command_m[0], self.ff.p_m[0]
        robots = [self.domains[i].robot for i in idx]
        ea = np.array([[r.cable.stiffness_ea_n] for r in robots])
        weight = np.array([r.end_effector_mass_kg * r.gravity_m_s2 for r in robots])
        m = len(idx)
        p0, ok = equilibrium_positions(
            ph.pulley_minus_offset(idx),
            np.tile(command, (m, 1)),
            ea,
            weight,
            np.tile(guess, (m, 1)),
        )
        for j, i in enumerate(idx):
            d = self.domains[i]
            ang, hgt = d.mast_angle_offset_rad, d.mast_height_offset_m
            p = p0[j] if ok[j] else equilibrium_position(d.robot, command, guess, ang, hgt)
            ph.reset_one(i, d.robot, p, ang, hgt)
        state = ph.state()
        self._read(state, mask, first=True)
        self.k[mask] = self.slack_run[mask] = self.slack_steps[mask] = 0
        self.collided[mask] = False
        self.prev_action[mask] = 0.0
        self.prev_tension[mask] = state.tension_n[mask]
        n = self.num_envs
        return {
            "obstacles": _objects(self.obstacles),
            "t_s": np.zeros(n),
            "k": np.zeros(n, dtype=np.int64),
            "domain": _domain_batch(self.domains, mask),
            "mast_measured": self.masts.copy(),
        }

    def _read(self, state, mask: np.ndarray, first: bool) -> None:
        """Sensor readings (each sub-env's own Generator, 4 channels as read_sensors) and the
        clearance of the sub-envs in ``mask``."""
        values = (state.tension_n, state.p_m, state.mast_angle_rad, state.mast_height_m)
        for i in np.flatnonzero(mask):
            z = self._rngs[i].standard_normal(12).reshape(4, 3)
            noisy = [v[i] + s * zz for v, s, zz in zip(values, self.sigma[i], z, strict=True)]
            self.meas_t[i], self.meas_p[i] = noisy[0], noisy[1]
            reading = np.concatenate(noisy[2:])
            masts = self.task.measured_masts(reading, self.offset[i])
            b = state.p_m[i] + attachment_offsets(self.physics.robots[i])
            dist = segment_distances(b, state.pulley_m[i], self.obstacles[i])
            self.clearance[i] = dist.min(axis=1) if dist.shape[1] else np.inf
            true = np.concatenate([state.mast_angle_rad[i], state.mast_height_m[i]])
            if first:
                self.masts[i], self.prev_masts[i], self.true_masts[i] = masts, masts, true
            else:
                self.prev_masts[i], self.masts[i] = self.masts[i], masts
                self.motion[i], self.true_masts[i] = true - self.true_masts[i], true

    # --- step --------------------------------------------------------------------------------

    def step(self, actions):
        """Step every sub-env; sub-envs that end are reset as ``autoreset_mode`` says."""
        self._check_open()
        if not self._started:
            raise RuntimeError("call reset() before step()")
        a = check_actions(actions, self.action_space.shape)
        task, n = self.task, self.num_envs
        restart = self.autoreset.begin()
        if restart.any():  # stepped from step 0 with its draws undone, then reset
            rows = np.flatnonzero(restart)
            drawn = [self._rngs[i].bit_generator.state for i in rows]
            self.k[restart] = 0
        self.k += 1
        k = self.k
        self.target = target = task.targets(a)
        cmd = np.array(
            [
                f.command(int(k[i]), target[i], self.masts[i])
                for i, f in enumerate(self._feedforward)
            ]
        )
        self.physics.set_mast_targets(task.sim_targets(target, self.offset))
        amp, freq, phase = self.vib
        cmd = cmd + amp * np.sin(2 * np.pi * freq * (k * self.dt)[:, None] + phase)
        events = self.physics.step(cmd, self.n_substeps, interpolate=True)
        if not (events.finite | restart).all():
            bad = int(np.flatnonzero(~(events.finite | restart))[0])
            raise RuntimeError(f"the simulation of sub-env {bad} diverged at step {k[bad]}")
        state = self.physics.state(efforts=False)
        self._read(state, np.ones(n, dtype=bool), first=False)
        n_coll = np.count_nonzero(self.clearance <= 0.0, axis=1)
        self.collided |= n_coll > 0
        err = episode.tracking_error(state.p_m, self.ff.p_m[k])
        rate = episode.tension_rate(state.tension_n, self.prev_tension, self.dt)
        n_slack = episode.slack_count(events.slack)
        min_clear = self.clearance.min(axis=1)
        terms = task.reward_terms(min_clear, n_coll, err, events.tension_min_n, self.motion)
        self.slack_run = episode.next_slack_run(self.slack_run, n_slack)
        self.slack_steps += n_slack > 0
        terminated = task.terminated(events.overload, self.slack_run, err, n_coll)
        reward, terms = task.reward(terms, terminated)
        own_truncated = task.truncated(k, terminated)
        truncated = own_truncated
        if self.max_episode_steps is not None:
            truncated = own_truncated | (k >= self.max_episode_steps)
        self.prev_action, self.prev_tension = a, state.tension_n
        obs = self._observation()
        info = {
            "tracking_error_m": err,
            "path_error_m": episode.tracking_error(state.p_m, self.env._given[k]),
            "tensions_n": state.tension_n,
            "tension_rate_n_s": rate,
            "n_slack": n_slack.astype(np.int64),
            "overload": np.any(events.overload, axis=1),
            "reward_terms": {name: np.asarray(v, dtype=np.float64) for name, v in terms.items()},
            "t_s": k * self.dt,
            "p_m": state.p_m,
            "p_ref_m": self.ff.p_m[k],
            "min_clearance_m": min_clear,
            "n_collisions": n_coll.astype(np.int64),
            "cable_clearance_m": self.clearance.copy(),
            "mast_motion": self.motion.copy(),
            "tension_margin_n": events.tension_min_n.min(axis=1)
            - self.env.nominal.cable.tension_min_n,
            "k": k.copy(),
            "mast_measured": self.masts.copy(),
            "mast_target": target,
        }
        if restart.any():
            for i, st in zip(rows, drawn, strict=True):
                self._rngs[i].bit_generator.state = st

        def success() -> dict[str, np.ndarray]:
            return {"is_success": task.is_success(own_truncated, self.collided, self.slack_steps)}

        step = (obs, reward.astype(np.float64), terminated, truncated, info)
        last = (success, terminated | own_truncated)
        return self.autoreset.end(step, restart, last, self._reset_envs, self._observation)

    def _observation(self) -> np.ndarray:
        k = self.k
        ahead = np.minimum(k[:, None] + np.array(self.task.lookahead_steps), self.episode_steps)
        return self.task.observation(
            self.meas_p,
            self.ff.p_m[k],
            self.ff.p_m[ahead],
            self.masts,
            self.prev_masts,
            self.prev_action,
            self.features,
            self.clearance,
            self.meas_t,
            k,
        )

    def _check_open(self) -> None:
        if self.closed:
            raise RuntimeError("the vector env is closed; create a new one")

    def close_extras(self, **kwargs: Any) -> None:
        self.env.close()


def _objects(values: list) -> np.ndarray:
    out = np.full(len(values), None, dtype=object)
    for i, v in enumerate(values):
        out[i] = v
    return out


def _domain_batch(domains: list, mask: np.ndarray) -> dict[str, np.ndarray]:
    rows = [
        d.summary() if (m and d is not None) else None for d, m in zip(domains, mask, strict=True)
    ]
    first = next(r for r in rows if r is not None)
    return {
        key: np.array([(r or first)[key] for r in rows])
        if isinstance(first[key], np.ndarray)
        else np.array([(r or first)[key] for r in rows], dtype=type(first[key]))
        for key in first
    }
