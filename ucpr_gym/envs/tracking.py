"""``UCPR-v0``: residual correction of a planned reference on the simulated UCPR."""

from __future__ import annotations

from collections import deque
from pathlib import Path as FsPath
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.utils import EzPickle

from ucpr_gym.control.feedforward import FeedforwardExecutor
from ucpr_gym.envs import rewards
from ucpr_gym.envs.common import SimEnvMixin
from ucpr_gym.envs.randomization import EpisodeDomain, Randomization
from ucpr_gym.model.kinematics import cable_vectors, make_q
from ucpr_gym.params import RobotParams, default_robot, load_robot
from ucpr_gym.planning.paths import Path, load_path, paper_path
from ucpr_gym.planning.random_paths import random_path
from ucpr_gym.planning.reference import METHODS, Reference
from ucpr_gym.settings import RenderParams, SensorParams, SimParams
from ucpr_gym.sim.sensors import read_sensors
from ucpr_gym.sim.simulator import UcprSim
from ucpr_gym.validation import check_positive

__all__ = ["DEFAULT_SPEED", "UcprTrackingEnv"]

DEFAULT_SPEED = 8.0
DEFAULT_CONTROL_HZ = 50
OBS_CLIP = 10.0
_ERR_SCALE_M = 0.005
_RATE_SCALE_M_S = 0.05
_LOOKAHEAD_SCALE_M = 0.05
_LENGTH_SCALE_M = 0.005
_REWARD_DEFAULTS = {
    "tracking": 1.0,
    "tension_margin": 1.0,
    "slack": 10.0,
    "tension_smoothness": 0.05,
    "action_smoothness": 0.1,
    "failure": 100.0,
}
_OPTION_KEYS = ("planner", "path", "randomization")


class UcprTrackingEnv(SimEnvMixin, gym.Env, EzPickle):
    """Residual correction of a planned end-effector reference (``UCPR-v0``).

    ## Description
    The paper's UCPR (three cables from pulleys on masts, point-mass end-effector) follows a
    closed path planned per axis with a quintic, cycloid or double-S profile. A feedforward
    executor commands the winches from the *nominal* model (inverse kinematics, pre-stretch
    ``L0 = L/(1+T/EA)``, lag compensation ``τ·dL0/dt``); the simulated robot differs from it
    in payload, cable stiffness and damping, winch lag, mast calibration, winch vibration and
    noisy, delayed sensors, all drawn per episode. The agent adds a bounded correction to the
    feedforward each control step and is rewarded for tracking the reference with smooth,
    positive cable tension. Masts stay at their (miscalibrated) nominal state.

    ## Action Space
    ``Box(-1, 1, (3,), float32)``, scaled in :meth:`_correction` only. The action is the rate
    of a bounded correction δ: ``δ ← clip(δ + action · max_correction_rate_m_s · dt,
    ±max_correction_m)``. ``action_mode="cartesian"``: δ corrects the commanded end-effector
    position (m), turned into cable commands by inverse kinematics; ``action_mode="cable"``: δ
    corrects the three winch commands (m). A rate, not an absolute offset, because the cables
    are stiff: an offset that jumps between control steps is a velocity jump, which is exactly
    the tension impact the paper's planners exist to avoid (random absolute corrections of a
    few mm overload or slacken a cable within ~10 steps). Finite out-of-range actions are
    clipped; NaN/inf or a wrong shape raise ``ValueError``.

    ## Observation Space
    ``Box(-10, 10, (20 + 3·len(lookahead_s),), float32)``; every entry is clipped to ±10.

    | index | entry | unit / scale |
    |---|---|---|
    | 0-2 | measured tracking error ``p_meas − p_ref`` | / 5 mm |
    | 3-5 | its rate (finite difference of measurements) | / 50 mm/s |
    | 6-8, ... | ``p_ref(t + h_k) − p_meas`` for each lookahead ``h_k`` | / 50 mm |
    | next 3 | measured tensions | / (m_e g) nominal |
    | next 3 | winch rest lengths (encoders) minus the feedforward's | / 5 mm |
    | next 3 | previous action | 1 |
    | next 3 | current correction δ | / max_correction_m |
    | last 2 | loop phase ``sin 2πφ, cos 2πφ`` | 1 |

    Measurements are ``sensor_delay_steps`` control steps old.

    ## Rewards
    ``Σ w_k · term_k`` with the terms of :mod:`ucpr_gym.envs.rewards` and default weights
    ``reward_weights={"tracking": 1, "tension_margin": 1, "slack": 10,
    "tension_smoothness": 0.05, "action_smoothness": 0.1, "failure": 100}``: tracking =
    −|p_true − p_ref| / 5 mm; tension_margin = −Σ max(0, (T_safe − T)/T_safe)² with
    ``T_safe = tension_safe_n``; slack = −(cables slack in the step); tension_smoothness =
    −mean((dT/dt)/50 N/s)²; action_smoothness = −mean((a − a_prev)²); failure = −1 on the
    step that terminates the episode (every other term is ≤ 0, so without it failing early
    would be the cheapest way out). ``info`` holds every term (``reward_terms``) and
    the raw metrics ``tracking_error_m``, ``path_error_m``, ``tensions_n``,
    ``tension_rate_n_s``, ``n_slack``, ``slack``, ``measured_error_m``, ``winch_length_m``
    (the winch encoders: rest lengths, as in the observation), ``correction_m``.

    ## Starting State
    At rest, settled in static equilibrium for the *actual* parameters with the winches at
    the nominal feedforward of the reference's start (so it starts with the payload sag).

    ## Episode End
    The environment truncates by itself after ``episode_steps`` steps, when the ``n_loops``
    loops are done (``n_loops · 80 s / speed · control_hz``; 500 for the defaults, which is the
    registered ``max_episode_steps``). For other settings pass ``max_episode_steps=-1`` (no
    extra TimeLimit) or ``env.unwrapped.episode_steps`` to ``gymnasium.make``.
    Truncated when the ``n_loops`` loops are done (``info["is_success"]``: no slack step and
    RMS tracking error below ``success_rms_m``). Terminated on cable overload (T > T_max in a
    substep), slack lasting ``max_slack_s``, or tracking error above ``max_error_m``.

    ## Arguments
    ``planner`` ("quintic", "cycloid", "double_s", "unplanned" or "random" per episode),
    ``path`` ("paper", "random" or a path YAML), ``speed`` (time-scale of the 80 s loop),
    ``control_hz`` (must divide ``1/physics_dt_s``), ``action_mode``, ``max_correction_m``,
    ``max_correction_rate_m_s``,
    ``lookahead_s``, ``n_loops``, ``reward_weights``, ``tension_safe_n``,
    ``randomization`` (True, False or a dict of ranges, see
    :class:`~ucpr_gym.envs.randomization.Randomization`), ``sensor_delay_steps``,
    ``robot`` (YAML path or RobotParams), ``success_rms_m``, ``max_error_m``, ``max_slack_s``,
    ``render_mode`` ("rgb_array" or "human"), ``width``, ``height``.

    ## Version History
    - v0: initial release.
    """

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": DEFAULT_CONTROL_HZ}

    def __init__(
        self,
        planner: str = "quintic",
        path: str = "paper",
        speed: float = DEFAULT_SPEED,
        control_hz: int = DEFAULT_CONTROL_HZ,
        action_mode: str = "cartesian",
        max_correction_m: float = 0.01,
        max_correction_rate_m_s: float = 0.01,
        lookahead_s: tuple[float, ...] = (0.1, 0.3),
        n_loops: int = 1,
        reward_weights: dict[str, float] | None = None,
        tension_safe_n: float = 5.0,
        randomization: bool | dict[str, Any] | Randomization = True,
        sensor_delay_steps: int = 1,
        robot: str | RobotParams | None = None,
        success_rms_m: float = 0.001,
        max_error_m: float = 0.05,
        max_slack_s: float = 0.1,
        render_mode: str | None = None,
        width: int = 320,
        height: int = 240,
    ):
        EzPickle.__init__(
            self,
            planner,
            path,
            speed,
            control_hz,
            action_mode,
            max_correction_m,
            max_correction_rate_m_s,
            lookahead_s,
            n_loops,
            reward_weights,
            tension_safe_n,
            randomization,
            sensor_delay_steps,
            robot,
            success_rms_m,
            max_error_m,
            max_slack_s,
            render_mode,
            width,
            height,
        )
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"render_mode must be None or one of "
                f"{self.metadata['render_modes']}, got {render_mode!r}"
            )
        if planner not in (*METHODS, "random"):
            raise ValueError(f"planner must be one of {(*METHODS, 'random')}, got {planner!r}")
        if action_mode not in ("cartesian", "cable"):
            raise ValueError(f"action_mode must be 'cartesian' or 'cable', got {action_mode!r}")
        self.nominal = _load_robot(robot)
        self.planner, self.action_mode = planner, action_mode
        self.speed = check_positive("speed", speed)
        self.max_correction_m = check_positive("max_correction_m", max_correction_m)
        self.max_correction_rate_m_s = check_positive(
            "max_correction_rate_m_s", max_correction_rate_m_s
        )
        self.tension_safe_n = check_positive("tension_safe_n", tension_safe_n)
        self.success_rms_m = check_positive("success_rms_m", success_rms_m)
        self.max_error_m = check_positive("max_error_m", max_error_m)
        self.lookahead_s = tuple(check_positive("lookahead_s entry", h) for h in lookahead_s)
        self.n_loops = _positive_int("n_loops", n_loops)
        self.sensor_delay_steps = _positive_int(
            "sensor_delay_steps", sensor_delay_steps, allow_zero=True
        )
        self.weights = dict(_REWARD_DEFAULTS)
        unknown = sorted(set(reward_weights or {}) - set(_REWARD_DEFAULTS))
        if unknown:
            raise ValueError(f"unknown reward weight(s) {unknown}; valid: {sorted(self.weights)}")
        self.weights.update({k: float(v) for k, v in (reward_weights or {}).items()})
        self.randomization = Randomization.from_config(randomization)
        self._path_choice = path
        self._fixed_path = None if path == "random" else _load_path(path)
        self.sim_params = SimParams()
        self.physics_dt = self.sim_params.physics_dt_s
        self.dt = 1.0 / check_positive("control_hz", control_hz)
        self.n_substeps = self.sim_params.substeps(self.dt)
        self.max_slack_steps = max(1, round(check_positive("max_slack_s", max_slack_s) / self.dt))
        self.loop_duration_s = (
            self._fixed_path.duration_s if self._fixed_path else 80.0
        ) / self.speed
        self.episode_steps = round(self.n_loops * self.loop_duration_s / self.dt)
        self.render_mode = render_mode
        self._sim = UcprSim(
            self.nominal,
            self.sim_params,
            SensorParams.ideal(),
            render_mode=render_mode,
            render=RenderParams(width_px=int(width), height_px=int(height)),
        )
        n_obs = 20 + 3 * len(self.lookahead_s)
        self._lookahead_steps = tuple(round(h / self.dt) for h in self.lookahead_s)
        self.observation_space = gym.spaces.Box(-OBS_CLIP, OBS_CLIP, (n_obs,), np.float32)
        self.action_space = gym.spaces.Box(-1.0, 1.0, (3,), np.float32)
        self._weight_n = self.nominal.end_effector_mass_kg * self.nominal.gravity_m_s2
        self._needs_reset = True

    # --- episode set-up ----------------------------------------------------------------------

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        options = self._reset_options(options, _OPTION_KEYS)
        rng = self.np_random
        planner = options.get("planner", self.planner)
        if planner == "random":
            planner = str(rng.choice(METHODS))
        if planner not in METHODS:
            raise ValueError(f"options['planner'] must be one of {METHODS}, got {planner!r}")
        path = options.get("path")
        if path is None:
            path = self._fixed_path or random_path(self.nominal, rng, self.speed, duration_s=80.0)
        elif not isinstance(path, Path):
            path = _load_path(path)
        if abs(path.duration_s / self.speed - self.loop_duration_s) > 1e-9:
            raise ValueError(
                f"path '{path.name}' lasts {path.duration_s} s; this env was built "
                f"for {self.loop_duration_s * self.speed} s loops"
            )
        rand = (
            Randomization.from_config(options["randomization"])
            if "randomization" in options
            else self.randomization
        )
        self.domain: EpisodeDomain = rand.sample(self.nominal, SensorParams(), rng)
        self.reference = Reference(path, planner, self.speed)
        self._executor = FeedforwardExecutor(self.nominal, self.reference)
        if self.n_loops > 1 and not path.closed:
            raise ValueError(f"n_loops={self.n_loops} needs a closed path; '{path.name}' is open")
        times = np.arange(self.episode_steps + 1) * self.dt
        loop_t = self.reference.duration_s
        times = times - loop_t * np.maximum(np.ceil(times / loop_t - 1e-9) - 1, 0)  # in [0, T]
        self._ff = self._executor.plan(times)
        self._given = self.reference.scaled_path.sample(times)[0]
        self._cable_vec = cable_vectors(self.nominal, make_q(self._ff.p_m))  # (N, cable, xyz)
        self._stretch = self._ff.rest_length_m / self._ff.cable_length_m
        # Settle at rest for the actual robot holding the nominal start command.
        d = self.domain
        state = self._settle(d, self._ff.command_m[0], self._ff.p_m[0])
        self._k = 0
        self._prev_action = np.zeros(3)
        self._correction_m = np.zeros(3)
        self._prev_tension = state.tension_n.copy()
        self._slack_run = 0
        self._sq_err, self._slack_steps = 0.0, 0
        reading = read_sensors(state, d.sensors, rng)
        self._readings = deque(
            [reading] * (self.sensor_delay_steps + 2), maxlen=self.sensor_delay_steps + 2
        )
        self._needs_reset = False
        info = {
            "planner": planner,
            "path": path.name,
            "domain": d.summary(),
            "measured_error_m": reading.p_m - self._ff.p_m[0],
            "correction_m": np.zeros(3),
            "winch_length_m": state.rest_length_m.copy(),
            "p_ref_m": self._ff.p_m[0].copy(),
            "reference_tension_n": self._ff.tension_n[0].copy(),
        }
        return self._observation(state.rest_length_m), info

    # --- stepping ----------------------------------------------------------------------------

    def _correction(self, action: np.ndarray) -> np.ndarray:
        """Winch commands for step k+1 from the action (the one place actions are scaled).

        The action is the rate of the correction: ``δ ← clip(δ + a·rate_max·dt, ±max)``.
        """
        k = self._k + 1
        step = action * (self.max_correction_rate_m_s * self.dt)
        self._correction_m = np.clip(
            self._correction_m + step, -self.max_correction_m, self.max_correction_m
        )
        cmd = self._ff.command_m[k].copy()
        if self.action_mode == "cable":
            return cmd + self._correction_m
        # Commanded position p_ref + δp: each cable vector A − B shortens by δp (exact IK).
        moved = np.sqrt(np.sum((self._cable_vec[k] - self._correction_m) ** 2, axis=1))
        return cmd + (moved - self._ff.cable_length_m[k]) * self._stretch[k]

    def step(self, action: np.ndarray):
        a = self._checked_action(action)
        cmd = self._correction(a) + self.domain.vibration_m((self._k + 1) * self.dt)
        events = self._sim.step(cmd, n_substeps=self.n_substeps, interpolate=True)
        self._k += 1
        state = self._sim.state()
        k = self._k
        reading = read_sensors(state, self.domain.sensors, self.np_random)
        self._readings.append(reading)
        err = float(np.linalg.norm(state.p_m - self._ff.p_m[k]))
        rate = (state.tension_n - self._prev_tension) / self.dt
        n_slack = int(np.count_nonzero(events.slack))
        terms = {
            "tracking": rewards.tracking(err, _ERR_SCALE_M),
            "tension_margin": rewards.tension_margin(events.tension_min_n, self.tension_safe_n),
            "slack": rewards.slack(n_slack),
            "tension_smoothness": rewards.tension_smoothness(rate, 50.0),
            "action_smoothness": rewards.action_smoothness(a, self._prev_action),
        }
        self._slack_run = self._slack_run + 1 if n_slack else 0
        self._sq_err += err**2
        self._slack_steps += int(n_slack > 0)
        terminated = bool(
            np.any(events.overload)
            or self._slack_run >= self.max_slack_steps
            or err > self.max_error_m
        )
        terms["failure"] = rewards.failure(terminated)
        reward = float(sum(self.weights[n] * v for n, v in terms.items()))
        truncated = bool(k >= self.episode_steps and not terminated)
        obs = self._observation(state.rest_length_m, a)
        self._prev_action, self._prev_tension = a, state.tension_n.copy()
        info = {
            "tracking_error_m": err,
            "path_error_m": float(np.linalg.norm(state.p_m - self._given[k])),
            "tensions_n": state.tension_n.copy(),
            "tension_rate_n_s": rate,
            "n_slack": n_slack,
            "slack": n_slack > 0,
            "overload": bool(np.any(events.overload)),
            "measured_error_m": self._readings[-1 - self.sensor_delay_steps].p_m
            - self._ff.p_m[k - min(self.sensor_delay_steps, k)],
            "reward_terms": terms,
            "correction_m": self._correction_m.copy(),
            "t_s": k * self.dt,
            "p_m": state.p_m.copy(),
            "p_ref_m": self._ff.p_m[k].copy(),
            "cable_length_m": state.cable_length_m.copy(),
            "winch_length_m": state.rest_length_m.copy(),
            "reference_cable_length_m": self._ff.cable_length_m[k].copy(),
            "reference_tension_n": self._ff.tension_n[k].copy(),
        }
        if terminated or truncated:
            self._needs_reset = True
            rms = float(np.sqrt(self._sq_err / k))
            info["rms_tracking_error_m"] = rms
            info["is_success"] = bool(
                truncated and self._slack_steps == 0 and rms < self.success_rms_m
            )
        return obs, reward, terminated, truncated, info

    def _observation(
        self, rest_length_m: np.ndarray, action: np.ndarray | None = None
    ) -> np.ndarray:
        delay = self.sensor_delay_steps
        now, before = self._readings[-1 - delay], self._readings[-2 - delay]
        k, k_obs = self._k, max(self._k - delay, 0)
        ff = self._ff
        obs = np.empty(self.observation_space.shape[0])
        err = now.p_m - ff.p_m[k_obs]
        obs[0:3] = err / _ERR_SCALE_M
        obs[3:6] = (err - (before.p_m - ff.p_m[max(k_obs - 1, 0)])) / (self.dt * _RATE_SCALE_M_S)
        j = 6
        for h in self._lookahead_steps:
            obs[j : j + 3] = (ff.p_m[min(k + h, self.episode_steps)] - now.p_m) / _LOOKAHEAD_SCALE_M
            j += 3
        obs[j : j + 3] = now.tension_n / self._weight_n
        obs[j + 3 : j + 6] = (rest_length_m - ff.rest_length_m[k]) / _LENGTH_SCALE_M
        obs[j + 6 : j + 9] = self._prev_action if action is None else action
        obs[j + 9 : j + 12] = self._correction_m / self.max_correction_m
        phase = 2 * np.pi * ((k * self.dt) % self.loop_duration_s) / self.loop_duration_s
        obs[j + 12], obs[j + 13] = np.sin(phase), np.cos(phase)
        return np.clip(obs, -OBS_CLIP, OBS_CLIP).astype(np.float32)

    # rendering / closing: SimEnvMixin


def _positive_int(name: str, value: object, allow_zero: bool = False) -> int:
    ok = isinstance(value, (int, np.integer)) and not isinstance(value, bool)
    if not ok or value < (0 if allow_zero else 1):
        raise ValueError(f"{name} must be an int >= {0 if allow_zero else 1}, got {value!r}")
    return int(value)


def _load_robot(robot: str | RobotParams | None) -> RobotParams:
    if robot is None:
        return default_robot()
    if isinstance(robot, RobotParams):
        return robot
    return load_robot(robot)


def _load_path(path: str | FsPath) -> Path:
    if path == "paper":
        return paper_path()
    if not isinstance(path, (str, FsPath)):
        raise ValueError(f"path must be 'paper', 'random' or a YAML file, got {path!r}")
    return load_path(path)
