"""The skeleton both UCPR environments share: construction, reset, step, render, close.

:class:`UcprEnvBase` runs an episode the same way for every task; a task fills in named
hooks (in the spirit of gym-pybullet-drones' ``BaseAviary._compute*`` and Gymnasium v5's
``_get_rew()``):

- ``_start_episode(options, rng) -> (state, info)``: scenario, domain (:meth:`_sample_domain`)
  and the settled simulator (:meth:`_settle`);
- ``_commands(action, k) -> (winch_m, *mast_targets)``: the action scaled to commands for
  step k (the env adds the domain's winch vibration);
- ``_sense(state, reading, first)``: keep what the observation and reward need of the new
  state and sensor reading;
- ``_observation() -> obs``;
- ``_reward_terms(state, events, action, error_m, rate_n_s, n_slack) -> terms`` and
  ``_failure(events, error_m) -> bool`` (whether the step terminates the episode);
- ``_info(state, events) -> dict`` (task-specific entries) and ``_episode_summary(truncated)``;
- ``_read_state()``, ``_vibration_m(k)``, ``_read_sensors(state)``: what a control step reads
  of the simulator and the domain (a task that runs several control steps per ``step`` may
  read less, or draw the same values for all of them at once).

:meth:`UcprEnvBase.step` is :meth:`~UcprEnvBase._control_step` (commands, physics, sensing,
reward, episode end; a :class:`ControlStep`) then :meth:`~UcprEnvBase._step_info` and the
observation; a task that runs several control steps per ``step`` (``UCPR-Masts-v1``) calls
the first per control step and builds info and observation once.

The computations behind the hooks are the task modules' pure, batched functions
(:mod:`ucpr_gym.envs.tracking.task`, :mod:`ucpr_gym.envs.masts.task_v0`,
:mod:`ucpr_gym.envs.episode`), which a batched backend calls too. The reward is
``self.task.reward(terms, terminated)`` and the truncation ``self.task.truncated(k, ...)``.

Randomness comes from ``self.np_random`` alone, drawn in this order: at reset the task's
scenario (UCPR-v0: the planner if ``"random"``, then a random path; UCPR-Masts-v0: the
obstacle layout), then the episode's domain (:meth:`Randomization.sample
<ucpr_gym.envs.randomization.Randomization.sample>`), then one sensor reading; at every
control step one sensor reading (``UCPR-Masts-v1`` draws a decision's readings at once: the
same draws in the same order). A batched backend that draws the same way from a per-env
Generator reproduces the single env's episodes.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Sequence
from typing import Any, NamedTuple

import gymnasium as gym
import numpy as np

from ucpr_gym.checks import check_positive
from ucpr_gym.envs import episode
from ucpr_gym.envs.arguments import load_robot_arg, reward_weights
from ucpr_gym.envs.horizon import SpecFollowsHorizon
from ucpr_gym.envs.randomization import EpisodeDomain, Randomization
from ucpr_gym.model.statics import equilibrium_position
from ucpr_gym.params import RobotParams
from ucpr_gym.settings import RenderParams, SensorParams, SimParams
from ucpr_gym.sim.sensors import SensorReading, read_sensors
from ucpr_gym.sim.simulator import UcprSim

__all__ = ["ControlStep", "UcprEnvBase"]


class ControlStep(NamedTuple):
    """What one control step produced (:meth:`UcprEnvBase._control_step`)."""

    state: Any
    events: Any
    error_m: float
    rate_n_s: np.ndarray
    n_slack: int
    terms: dict[str, Any]
    reward: Any
    terminated: bool
    truncated: bool


class UcprEnvBase(SpecFollowsHorizon, gym.Env, ABC):
    """An env that owns a :class:`~ucpr_gym.sim.simulator.UcprSim` and a task (module
    docstring); its ``spec.max_episode_steps`` is its ``horizon_steps`` (the ``step`` calls of an
    episode) and its ``metadata["render_fps"]`` its ``control_hz``.

    A subclass checks its own arguments, calls :meth:`_init_common`, sets ``self.task`` (with
    ``layout``, ``obs_clip``, ``reward`` and ``truncated``) and calls
    :meth:`_build_sim_and_spaces` last; ``self._ff`` (the feedforward plan, whose ``p_m`` is
    the reference) and ``self._given`` (the given path's samples) are set at construction or
    by ``_start_episode``. ``_option_keys`` lists the reset options it accepts.
    """

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 50}
    _option_keys: tuple[str, ...] = ("randomization",)

    # --- construction ------------------------------------------------------------------------

    def _init_common(
        self,
        *,
        robot: str | RobotParams | None,
        speed: float,
        control_hz: int,
        lookahead_s: Sequence[float],
        reward_weights_given: dict[str, float] | None,
        reward_defaults: dict[str, float],
        tension_safe_n: float,
        max_error_m: float,
        randomization: bool | dict[str, Any] | Randomization,
        max_slack_s: float,
    ) -> None:
        """Check and store the arguments every task has (in the order they are checked)."""
        self.nominal = load_robot_arg(robot)
        self.speed = check_positive("speed", speed)
        self.lookahead_s = tuple(check_positive("lookahead_s entry", h) for h in lookahead_s)
        self.tension_safe_n = check_positive("tension_safe_n", tension_safe_n)
        self.max_error_m = check_positive("max_error_m", max_error_m)
        self.weights = reward_weights(reward_weights_given, reward_defaults)
        self.randomization = Randomization.from_config(randomization)
        self.sim_params = SimParams()
        self.physics_dt = self.sim_params.physics_dt_s
        self.dt = 1.0 / check_positive("control_hz", control_hz)
        # a frame per step: RecordVideo plays at real speed whatever the control rate
        self.metadata = {**type(self).metadata, "render_fps": control_hz}
        self.n_substeps = self.sim_params.substeps(self.dt)
        self.max_slack_steps = max(1, round(check_positive("max_slack_s", max_slack_s) / self.dt))
        self._weight_n = self.nominal.end_effector_mass_kg * self.nominal.gravity_m_s2

    def _build_sim_and_spaces(self, n_actions: int, width: int, height: int) -> None:
        """The simulator (last, so that a bad argument leaves no server behind) and spaces."""
        self._sim = UcprSim(
            self.nominal,
            self.sim_params,
            SensorParams.ideal(),
            render_mode=self.render_mode,
            render=RenderParams(width_px=int(width), height_px=int(height)),
        )
        clip = self.task.obs_clip
        self.observation_space = gym.spaces.Box(-clip, clip, (self.task.layout.size,), np.float32)
        self.action_space = gym.spaces.Box(-1.0, 1.0, (n_actions,), np.float32)
        self._needs_reset = True

    @property
    def observation_names(self) -> tuple[str, ...]:
        """One name per observation entry (e.g. ``err_x``, ``tension_1``)."""
        return self.task.layout.names

    @property
    def observation_slices(self) -> dict[str, slice]:
        """The slice of each observation group (e.g. ``obs[slices["err"]]``)."""
        return dict(self.task.layout.slices)

    # --- episode -----------------------------------------------------------------------------

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        options = self._reset_options(options, self._option_keys)
        rng = self.np_random
        state, info = self._start_episode(options, rng)
        self._k, self._slack_run, self._slack_steps, self._sq_err = 0, 0, 0, 0.0
        self._prev_action = np.zeros(self.action_space.shape[0])
        self._prev_tension = state.tension_n.copy()
        self._sense(state, read_sensors(state, self.domain.sensors, rng), first=True)
        self._needs_reset = False
        info.update(self._reset_info(state))
        return self._observation(), info

    def step(self, action: np.ndarray):
        a = self._checked_action(action)
        step = self._control_step(a)
        info = self._step_info(step)
        return (
            self._observation(),
            float(step.reward),
            step.terminated,
            step.truncated,
            info,
        )

    def _control_step(self, a: np.ndarray, score: bool = True) -> ControlStep:
        """Advance one control step with the checked action ``a``: commands, physics,
        sensing, reward and episode end (everything of :meth:`step` but its info and
        observation, so that a task running several control steps per ``step`` builds
        those only when it needs them). ``score=False`` leaves the reward terms and the
        reward None, for a task that scores its control steps afterwards."""
        k = self._k + 1
        winch_m, *masts = self._commands(a, k)
        cmd = winch_m + self._vibration_m(k)
        events = self._sim.step(cmd, *masts, n_substeps=self.n_substeps, interpolate=True)
        self._k = k
        state = self._read_state()
        self._sense(state, self._read_sensors(state), first=False)
        err = float(episode.tracking_error(state.p_m, self._ff.p_m[k]))
        rate = episode.tension_rate(state.tension_n, self._prev_tension, self.dt)
        n_slack = int(episode.slack_count(events.slack))
        terms = self._reward_terms(state, events, a, err, rate, n_slack) if score else None
        self._slack_run = int(episode.next_slack_run(self._slack_run, n_slack))
        self._sq_err += err**2
        self._slack_steps += int(n_slack > 0)
        terminated = bool(self._failure(events, err))
        reward, terms = self.task.reward(terms, terminated) if score else (None, None)
        truncated = bool(self.task.truncated(k, terminated))
        self._prev_action, self._prev_tension = a, state.tension_n.copy()
        if terminated or truncated:
            self._needs_reset = True
        return ControlStep(state, events, err, rate, n_slack, terms, reward, terminated, truncated)

    def _read_state(self) -> Any:
        """The simulator's state after a control step (what the hooks and info read)."""
        return self._sim.state()

    def _vibration_m(self, k: int) -> np.ndarray:
        """The domain's winch vibration (3,) at step ``k``."""
        return self.domain.vibration_m(k * self.dt)

    def _read_sensors(self, state: Any) -> SensorReading:
        """One sensor reading of ``state`` (noise from ``self.np_random``)."""
        return read_sensors(state, self.domain.sensors, self.np_random)

    def _step_info(self, step: ControlStep) -> dict[str, Any]:
        """The ``info`` of the control step just run (``step``: what it returned)."""
        state, k = step.state, self._k
        info = {
            "tracking_error_m": step.error_m,
            "path_error_m": float(episode.tracking_error(state.p_m, self._given[k])),
            "tensions_n": state.tension_n.copy(),
            "tension_rate_n_s": step.rate_n_s,
            "n_slack": step.n_slack,
            "overload": bool(step.events.overload.any()),
            "reward_terms": {name: float(v) for name, v in step.terms.items()},
            "t_s": k * self.dt,
            "p_m": state.p_m.copy(),
            "p_ref_m": self._ff.p_m[k].copy(),
            **self._info(state, step.events),
        }
        if step.terminated or step.truncated:
            info.update(self._episode_summary(step.truncated))
        return info

    def _sample_domain(self, options: dict[str, Any], rng: np.random.Generator) -> EpisodeDomain:
        """This episode's domain from ``options["randomization"]`` or the env's ranges."""
        rand = (
            Randomization.from_config(options["randomization"])
            if "randomization" in options
            else self.randomization
        )
        self.domain = rand.sample(self.nominal, SensorParams(), rng)
        return self.domain

    def _settle(self, domain: Any, rest_length_m: np.ndarray, p_guess_m: np.ndarray) -> Any:
        """Reset the simulator at rest where the *actual* robot of ``domain`` hangs on the
        nominal start command ``rest_length_m``; draw the reference. Returns the sim state."""
        d = domain
        p0 = equilibrium_position(
            d.robot, rest_length_m, p_guess_m, d.mast_angle_offset_rad, d.mast_height_offset_m
        )
        state = self._sim.reset(p0, d.mast_angle_offset_rad, d.mast_height_offset_m, robot=d.robot)
        if self.render_mode is not None:
            self._sim.set_reference_path(self.reference.sample(self.reference.times(0.05))[0])
        return state

    def _checked_action(self, action: np.ndarray) -> np.ndarray:
        """The action clipped to [-1, 1]; raises before reset, after close, on a wrong shape
        or a non-finite value (nothing is changed then)."""
        if self._needs_reset:
            self._sim.client  # noqa: B018 - clear error after close
            raise RuntimeError("call reset() before step() (the episode has ended or not begun)")
        a = np.asarray(action, dtype=float)
        shape = self.action_space.shape
        if a.shape != shape:
            raise ValueError(f"action must have shape {shape}, got {a.shape}")
        if not np.all(np.isfinite(a)):
            raise ValueError(f"action must be finite, got {a.tolist()}")
        return np.clip(a, -1.0, 1.0)

    def _reset_options(
        self, options: dict[str, Any] | None, allowed: Sequence[str]
    ) -> dict[str, Any]:
        """A copy of ``options``; raises if the env is closed or a key is unknown."""
        self._sim.client  # noqa: B018 - clear error after close
        options = dict(options or {})
        unknown = sorted(set(options) - set(allowed))
        if unknown:
            raise ValueError(f"unknown reset option(s) {unknown}; valid: {list(allowed)}")
        return options

    # --- hooks -------------------------------------------------------------------------------

    @abstractmethod
    def _start_episode(self, options: dict[str, Any], rng: np.random.Generator) -> tuple[Any, dict]:
        """Draw the scenario and domain, settle the simulator; returns (state, reset info)."""

    @abstractmethod
    def _commands(self, action: np.ndarray, k: int) -> tuple[np.ndarray, ...]:
        """Winch commands (and mast targets) for step ``k`` from the clipped action."""

    @abstractmethod
    def _sense(self, state: Any, reading: SensorReading, first: bool) -> None:
        """Take in the new state and sensor reading (``first``: the reset's reading)."""

    @abstractmethod
    def _observation(self) -> np.ndarray:
        """The observation now (float32, clipped)."""

    @abstractmethod
    def _reward_terms(
        self,
        state: Any,
        events: Any,
        action: np.ndarray,
        error_m: float,
        rate_n_s: np.ndarray,
        n_slack: int,
    ) -> dict[str, Any]:
        """Every reward term of the step but ``failure``."""

    @abstractmethod
    def _failure(self, events: Any, error_m: float) -> Any:
        """Whether the step terminates the episode."""

    def _reset_info(self, state: Any) -> dict[str, Any]:
        return {}

    def _info(self, state: Any, events: Any) -> dict[str, Any]:
        return {}

    def _episode_summary(self, truncated: bool) -> dict[str, Any]:
        return {}

    # --- rendering / closing -----------------------------------------------------------------

    def render(self):
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode")
            return None
        return self._sim.render()

    def close(self) -> None:
        if hasattr(self, "_sim"):
            self._sim.close()
        self._needs_reset = True
