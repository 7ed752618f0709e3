"""``UCPR-Masts-v0``: move the masts so the cables clear obstacles while the end-effector tracks."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.utils import EzPickle

from ucpr_gym.control.feedforward import FeedforwardExecutor
from ucpr_gym.control.mast_limits import MastLimits
from ucpr_gym.envs import rewards
from ucpr_gym.envs.common import SimEnvMixin
from ucpr_gym.envs.mast_feedforward import MastFeedforward, obstacle_features
from ucpr_gym.envs.randomization import EpisodeDomain, Randomization
from ucpr_gym.envs.scenarios import ScenarioGenerator, obstacles_from_config
from ucpr_gym.envs.tracking import _load_path, _load_robot, _positive_int
from ucpr_gym.params import RobotParams
from ucpr_gym.planning.reference import Reference
from ucpr_gym.settings import RenderParams, SensorParams, SimParams
from ucpr_gym.sim.sensors import read_sensors
from ucpr_gym.sim.simulator import UcprSim
from ucpr_gym.validation import check_positive

__all__ = ["DEFAULT_MAST_SPEED", "UcprMastsEnv"]

DEFAULT_MAST_SPEED = 4.0
OBS_CLIP = 10.0
_REWARD_DEFAULTS = {
    "clearance": 1.0,
    "collision": 10.0,
    "tracking": 0.1,
    "tension_margin": 1.0,
    "mast_effort": 0.1,
    "failure": 100.0,
}
_OPTION_KEYS = ("obstacles", "randomization")


class UcprMastsEnv(SimEnvMixin, gym.Env, EzPickle):
    """Reconfigure the masts so that no cable touches an obstacle (``UCPR-Masts-v0``).

    ## Description
    The end-effector follows the paper's loop (quintic plan) at ``speed``; 1 to
    ``max_obstacles`` floor-standing boxes and cylinders stand between the masts and the path
    (:mod:`ucpr_gym.envs.scenarios`: each is hit by a cable with the masts fixed, and the
    scripted mast planner solves every layout). The agent moves the three mast angles and
    heights; the winch commands follow automatically (inverse kinematics of the reference with
    the mast state the encoders measure, pre-stretch ``L0 = L/(1+T/EA)`` with the
    inverse-dynamics tension at that mast state, winch-lag compensation), so the end-effector
    keeps tracking while the masts move. Domain randomisation as in ``UCPR-v0``.

    ## Action Space
    ``Box(-1, 1, (6,), float32)``: mast angle (3) and height (3) *targets*, scaled linearly to
    the travel (±30°, ±0.2 m by default; 0 = nominal) in :meth:`_targets` only. Targets, not
    rates: the simulator's set-points move to them rate- and acceleration-limited (0.5 rad/s,
    2 rad/s²; 0.05 m/s, 0.5 m/s²), so a jumping target never makes a pulley jump, the decision
    the task asks for is a configuration, and zero is the fixed-mast baseline. Neighbouring
    masts stay ≥ 60° apart by the travel limits alone (nominally 120°, ±30° each), so masts
    cannot collide. Finite out-of-range actions are clipped; NaN/inf or a wrong shape raise.

    ## Observation Space
    ``Box(-10, 10, (32 + 3·len(lookahead_s) + 10·max_obstacles,), float32)``, clipped to ±10.

    | entries | meaning | scale |
    |---|---|---|
    | 3 | measured end-effector position | / 0.2 m |
    | 3 | measured tracking error | / 5 mm |
    | 3 per lookahead | ``p_ref(t + h) − p_meas`` | / 0.1 m |
    | 6 | measured mast angles, heights | / travel |
    | 6 | their rates | / rate limit |
    | 6 | previous action (targets) | 1 |
    | 10 per obstacle | mask, centre − p_meas, half size, box, cos 2ψ, sin 2ψ | /0.5 m, /0.2 m |
    | 3 | per-cable clearance (min over obstacles) | / 0.1 m, ≤ 10 |
    | 3 | measured tensions | / (m_e g) |
    | 2 | loop phase sin, cos | 1 |

    ## Rewards
    ``Σ w_k · term_k`` (weights ``reward_weights``; defaults clearance 1, collision 10,
    tracking 0.1, tension_margin 1, mast_effort 0.1, failure 100): clearance =
    −max(0, (d_safe − d)/d_safe) of the smallest cable-obstacle distance d
    (``safe_clearance_m``); collision = −(cables touching an obstacle, analytic distance on
    the simulator's true state); tracking = −|p − p_ref| / 5 mm; tension_margin as in
    UCPR-v0 (``tension_safe_n``); mast_effort = −mean((Δmast / (rate limit · dt))²);
    failure = −1 on the step that terminates the episode (a PPO agent trained without it
    learned to end episodes by slackening a cable, the cheapest way out of the clearance
    penalties). ``info``: every term, ``min_clearance_m``, ``n_collisions``,
    ``cable_clearance_m``, ``mast_motion`` (6,), ``tension_margin_n`` (min tension − T_min),
    the measured mast state, the UCPR-v0 metrics, and at the end ``is_success`` (loop done
    with no collision and no slack).

    ## Starting State
    Masts nominal (plus calibration error), end-effector settled at static equilibrium for the
    actual parameters; obstacles from the seeded generator or ``options["obstacles"]``.

    ## Episode End
    Truncated after the loop (``80 s / speed · control_hz`` steps: 1000 by default).
    Terminated on a collision (``terminate_on_collision``), cable overload, slack lasting
    ``max_slack_s`` or a tracking error above ``max_error_m``.

    ## Arguments
    ``speed``, ``control_hz``, ``max_obstacles``, ``lookahead_s``, ``reward_weights``,
    ``safe_clearance_m``, ``tension_safe_n``, ``terminate_on_collision``, ``randomization``,
    ``robot``, ``path`` ("paper" or a YAML path), ``planner`` (reference profile),
    ``max_error_m``, ``max_slack_s``, ``render_mode``, ``width``, ``height``.

    ## Version History
    - v0: initial release.
    """

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 50}

    def __init__(
        self,
        speed: float = DEFAULT_MAST_SPEED,
        control_hz: int = 50,
        max_obstacles: int = 1,
        lookahead_s: tuple[float, ...] = (0.5, 1.5, 3.0),
        reward_weights: dict[str, float] | None = None,
        safe_clearance_m: float = 0.03,
        tension_safe_n: float = 3.0,
        terminate_on_collision: bool = True,
        randomization: bool | dict[str, Any] | Randomization = True,
        robot: str | RobotParams | None = None,
        path: str = "paper",
        planner: str = "quintic",
        max_error_m: float = 0.05,
        max_slack_s: float = 0.1,
        render_mode: str | None = None,
        width: int = 320,
        height: int = 240,
    ):
        EzPickle.__init__(
            self,
            speed,
            control_hz,
            max_obstacles,
            lookahead_s,
            reward_weights,
            safe_clearance_m,
            tension_safe_n,
            terminate_on_collision,
            randomization,
            robot,
            path,
            planner,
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
        self.nominal = _load_robot(robot)
        self.speed = check_positive("speed", speed)
        self.max_obstacles = _positive_int("max_obstacles", max_obstacles)
        self.lookahead_s = tuple(check_positive("lookahead_s entry", h) for h in lookahead_s)
        self.safe_clearance_m = check_positive("safe_clearance_m", safe_clearance_m)
        self.tension_safe_n = check_positive("tension_safe_n", tension_safe_n)
        self.max_error_m = check_positive("max_error_m", max_error_m)
        self.terminate_on_collision = bool(terminate_on_collision)
        unknown = sorted(set(reward_weights or {}) - set(_REWARD_DEFAULTS))
        if unknown:
            raise ValueError(
                f"unknown reward weight(s) {unknown}; valid: {sorted(_REWARD_DEFAULTS)}"
            )
        self.weights = {
            **_REWARD_DEFAULTS,
            **{k: float(v) for k, v in (reward_weights or {}).items()},
        }
        self.randomization = Randomization.from_config(randomization)
        self.sim_params = SimParams()
        self.dt = 1.0 / check_positive("control_hz", control_hz)
        self.n_substeps = self.sim_params.substeps(self.dt)
        self.max_slack_steps = max(1, round(check_positive("max_slack_s", max_slack_s) / self.dt))
        self.reference = Reference(_load_path(path), planner, self.speed)
        self.episode_steps = round(self.reference.duration_s / self.dt)
        times = np.arange(self.episode_steps + 1) * self.dt
        self._ff = FeedforwardExecutor(self.nominal, self.reference).plan(
            np.minimum(times, self.reference.duration_s)
        )
        self._acc = self.reference.sample(np.minimum(times, self.reference.duration_s))[2]
        self._given = self.reference.scaled_path.sample(
            np.minimum(times, self.reference.duration_s)
        )[0]
        self.generator = ScenarioGenerator(
            self.nominal,
            self._ff.p_m,
            self._acc,
            self.dt,
            n_obstacles=(1, self.max_obstacles),
            planner_kwargs={"actuators": self.sim_params.actuators},
        )
        self.limits = MastLimits.from_params(self.nominal, self.sim_params.actuators)
        self._feedforward = MastFeedforward(
            self.nominal, self._ff, self._acc, self.dt, self.limits, self.sim_params.physics_dt_s
        )
        self.render_mode = render_mode
        self._sim = UcprSim(
            self.nominal,
            self.sim_params,
            SensorParams.ideal(),
            render_mode=render_mode,
            render=RenderParams(width_px=int(width), height_px=int(height)),
        )
        n_obs = 32 + 3 * len(self.lookahead_s) + 10 * self.max_obstacles
        self.observation_space = gym.spaces.Box(-OBS_CLIP, OBS_CLIP, (n_obs,), np.float32)
        self.action_space = gym.spaces.Box(-1.0, 1.0, (6,), np.float32)
        self._weight_n = self.nominal.end_effector_mass_kg * self.nominal.gravity_m_s2
        self._effort_scale = self.limits.rate * self.dt
        self._needs_reset = True

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        options = self._reset_options(options, _OPTION_KEYS)
        rng = self.np_random
        if "obstacles" in options:
            obstacles = obstacles_from_config(options["obstacles"])
            if len(obstacles) > self.max_obstacles:
                raise ValueError(
                    f"options['obstacles'] has {len(obstacles)} obstacles; this "
                    f"env observes at most max_obstacles={self.max_obstacles}"
                )
        else:
            obstacles = self.generator.sample(rng).obstacles
        self.obstacles = obstacles
        rand = (
            Randomization.from_config(options["randomization"])
            if "randomization" in options
            else self.randomization
        )
        self.domain: EpisodeDomain = rand.sample(self.nominal, SensorParams(), rng)
        d = self.domain
        self._sim.set_obstacles(obstacles)
        state = self._settle(d, self._ff.command_m[0], self._ff.p_m[0])
        self._feedforward.reset()
        self._obs_features = obstacle_features(obstacles, self.max_obstacles)
        self._k, self._slack_run, self._collided, self._slack_steps = 0, 0, False, 0
        self._prev_action = np.zeros(6)
        self._prev_tension = state.tension_n.copy()
        self._true_masts = np.concatenate([state.mast_angle_rad, state.mast_height_m])
        self._reading = read_sensors(state, d.sensors, rng)
        self._masts = self._measured_masts(self._reading)
        self._prev_masts = self._masts.copy()
        self._clear = self._sim.clearance(state)
        self._needs_reset = False
        info = {
            "obstacles": obstacles,
            "t_s": 0.0,
            "k": 0,
            "domain": d.summary(),
            "mast_measured": self._masts.copy(),
        }
        return self._observation(), info

    def _measured_masts(self, reading) -> np.ndarray:
        """Encoder readings in the model's coordinates (the calibration error is unknown)."""
        return np.concatenate(
            [
                reading.mast_angle_rad - self.domain.mast_angle_offset_rad,
                reading.mast_height_m - self.domain.mast_height_offset_m,
            ]
        )

    def _targets(self, action: np.ndarray) -> np.ndarray:
        """Mast targets (6,) in model coordinates from the action (the one place it is
        scaled): ``low + (a + 1)/2 · (high − low)``, so 0 is the middle of the travel."""
        lim = self.limits
        return lim.low + 0.5 * (action + 1.0) * (lim.high - lim.low)

    def step(self, action: np.ndarray):
        a = self._checked_action(action)
        target = self._targets(a)
        k = self._k + 1
        cmd = self._feedforward.command(k, target, self._masts) + self.domain.vibration_m(
            k * self.dt
        )
        d = self.domain
        lim = self.limits
        sim_target = np.clip(
            target + np.concatenate([d.mast_angle_offset_rad, d.mast_height_offset_m]),
            lim.low,
            lim.high,
        )
        events = self._sim.step(
            cmd, sim_target[:3], sim_target[3:], n_substeps=self.n_substeps, interpolate=True
        )
        self._k = k
        state = self._sim.state()
        self._reading = read_sensors(state, d.sensors, self.np_random)
        self._prev_masts, self._masts = self._masts, self._measured_masts(self._reading)
        self._clear = clear = self._sim.clearance(state)
        n_coll = int(np.count_nonzero(clear.colliding))
        min_clear = float(clear.min_distance_m.min())
        err = float(np.linalg.norm(state.p_m - self._ff.p_m[k]))
        rate = (state.tension_n - self._prev_tension) / self.dt
        n_slack = int(np.count_nonzero(events.slack))
        true_masts = np.concatenate([state.mast_angle_rad, state.mast_height_m])
        motion, self._true_masts = true_masts - self._true_masts, true_masts
        terms = {
            "clearance": rewards.clearance(min_clear, self.safe_clearance_m),
            "collision": rewards.collision(n_coll),
            "tracking": rewards.tracking(err, 0.005),
            "tension_margin": rewards.tension_margin(events.tension_min_n, self.tension_safe_n),
            "mast_effort": rewards.mast_effort(motion, self._effort_scale),
        }
        self._slack_run = self._slack_run + 1 if n_slack else 0
        self._slack_steps += int(n_slack > 0)
        self._collided = self._collided or n_coll > 0
        terminated = bool(
            np.any(events.overload)
            or self._slack_run >= self.max_slack_steps
            or err > self.max_error_m
            or (self.terminate_on_collision and n_coll > 0)
        )
        terms["failure"] = rewards.failure(terminated)
        reward = float(sum(self.weights[n] * v for n, v in terms.items()))
        truncated = bool(k >= self.episode_steps and not terminated)
        self._prev_action, self._prev_tension = a, state.tension_n.copy()
        info = {
            "tracking_error_m": err,
            "path_error_m": float(np.linalg.norm(state.p_m - self._given[k])),
            "tensions_n": state.tension_n.copy(),
            "tension_rate_n_s": rate,
            "n_slack": n_slack,
            "min_clearance_m": min_clear,
            "n_collisions": n_coll,
            "cable_clearance_m": clear.min_distance_m.copy(),
            "mast_motion": motion,
            "tension_margin_n": float(
                events.tension_min_n.min() - self.nominal.cable.tension_min_n
            ),
            "overload": bool(np.any(events.overload)),
            "reward_terms": terms,
            "t_s": k * self.dt,
            "k": k,
            "mast_measured": self._masts.copy(),
            "mast_target": target,
            "p_m": state.p_m.copy(),
            "p_ref_m": self._ff.p_m[k].copy(),
        }
        if terminated or truncated:
            self._needs_reset = True
            info["is_success"] = bool(truncated and not self._collided and self._slack_steps == 0)
        return self._observation(), reward, terminated, truncated, info

    def _observation(self) -> np.ndarray:
        r, k, dt = self._reading, self._k, self.dt
        look = [
            (self._ff.p_m[min(k + round(h / dt), self.episode_steps)] - r.p_m) / 0.1
            for h in self.lookahead_s
        ]
        lim = self.limits
        rate = (self._masts - self._prev_masts) / dt / lim.rate
        phase = 2 * np.pi * k / self.episode_steps
        feats = self._obs_features.copy()
        feats[:, 1:4] -= np.where(feats[:, :1] > 0, r.p_m / 0.5, 0.0)
        clear = np.minimum(self._clear.min_distance_m / 0.1, OBS_CLIP)
        obs = np.concatenate(
            [
                r.p_m / 0.2,
                (r.p_m - self._ff.p_m[k]) / 0.005,
                *look,
                self._masts / lim.high,
                rate,
                self._prev_action,
                feats.ravel(),
                clear,
                r.tension_n / self._weight_n,
                [np.sin(phase), np.cos(phase)],
            ]
        )
        return np.clip(obs, -OBS_CLIP, OBS_CLIP).astype(np.float32)
