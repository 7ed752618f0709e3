"""``UCPR-v0``: residual correction of a planned reference on the simulated UCPR."""

from __future__ import annotations

from collections import deque
from typing import Any

import numpy as np
from gymnasium.utils import EzPickle

from ucpr_gym.checks import check_positive
from ucpr_gym.control.feedforward import FeedforwardExecutor, FeedforwardPlan
from ucpr_gym.envs.arguments import (
    MAX_EPISODE_STEPS,
    bounded_steps,
    check_render_mode,
    positive_int,
    round_digits,
)
from ucpr_gym.envs.base import UcprEnvBase
from ucpr_gym.envs.randomization import Randomization
from ucpr_gym.envs.tracking.references import TrackingReferences
from ucpr_gym.envs.tracking.task import REWARD_DEFAULTS, TrackingTask
from ucpr_gym.model.kinematics import cable_vectors, make_q
from ucpr_gym.params import RobotParams
from ucpr_gym.planning.paths.reference import METHODS, TOPP

__all__ = ["DEFAULT_SPEED", "UcprTrackingEnv"]

DEFAULT_SPEED = 8.0
DEFAULT_CONTROL_HZ = 50


class UcprTrackingEnv(UcprEnvBase, EzPickle):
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
    ``Box(-1, 1, (3,), float32)``, scaled only by
    :func:`~ucpr_gym.envs.tracking.task.next_correction` (:meth:`action_for_correction`
    inverts it, for scripted policies). The action is the rate of a bounded correction δ:
    ``δ ← clip(δ + action · max_correction_rate_m_s · dt, ±max_correction_m)``.
    ``action_mode="cartesian"``: δ corrects the commanded end-effector position (m), turned
    into cable commands by inverse kinematics; ``action_mode="cable"``: δ corrects the three
    winch commands (m). A rate, not an absolute offset, because the cables
    are stiff: an offset that jumps between control steps is a velocity jump, which is exactly
    the tension impact the paper's planners exist to avoid (random absolute corrections of a
    few mm overload or slacken a cable within ~10 steps). Finite out-of-range actions are
    clipped; NaN/inf or a wrong shape raise ``ValueError``.

    ## Observation Space
    ``Box(-10, 10, (20 + 3·len(lookahead_s),), float32)``; every entry is clipped to ±10.

    | group | entries | quantity | unit / scale |
    |---|---|---|---|
    | ``err`` | 3 | measured tracking error ``p_meas − p_ref`` | / 5 mm |
    | ``err_rate`` | 3 | its rate (finite difference of measurements) | / 50 mm/s |
    | ``lookahead_<h>s`` | 3 each | ``p_ref(t + h) − p_meas`` for each lookahead ``h`` | / 50 mm |
    | ``tension`` | 3 | measured tensions | / (m_e g) nominal |
    | ``winch_length`` | 3 | winch rest lengths (encoders) minus the feedforward's | / 5 mm |
    | ``prev_action`` | 3 | previous action | 1 |
    | ``correction`` | 3 | current correction δ | / max_correction_m |
    | ``phase`` | 2 | loop phase ``sin 2πφ, cos 2πφ`` | 1 |

    In this order; ``env.unwrapped.observation_names`` names every entry (``err_x``,
    ``lookahead_0.1s_y``, ``tension_1``, ...; the action and correction entries end in
    ``x, y, z`` for ``action_mode="cartesian"`` and ``1, 2, 3`` for ``"cable"``) and
    ``env.unwrapped.observation_slices`` maps each group to its slice; both come from
    :func:`~ucpr_gym.envs.tracking.task.tracking_layout`, which the observation code uses.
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
    loops are done (``n_loops · 80 s / speed · control_hz``; 500 for the defaults; with
    "topp" the time-optimal loop duration replaces 80 s). The id is registered without a
    fixed ``max_episode_steps``; ``env.spec.max_episode_steps`` reports ``episode_steps`` for
    every setting.
    Truncated when the ``n_loops`` loops are done (``info["is_success"]``: no slack step and
    RMS tracking error below ``success_rms_m``). Terminated on cable overload (T > T_max in a
    substep), slack lasting ``max_slack_s``, or tracking error above ``max_error_m``.

    ## Arguments
    ``planner`` ("quintic", "cycloid", "double_s", "unplanned", "random": one of those four
    per episode, or "topp": the time-optimal timing of the path for the nominal robot,
    :class:`~ucpr_gym.planning.paths.reference.Reference`, where ``speed`` is the fraction of the
    time-optimal speed and the path must be fixed), ``path`` ("paper", "random" or a path
    YAML), ``speed`` (time-scale of the 80 s loop),
    ``control_hz`` (must divide ``1/physics_dt_s``), ``action_mode``, ``max_correction_m``,
    ``max_correction_rate_m_s``,
    ``lookahead_s``, ``n_loops``, ``reward_weights``, ``tension_safe_n``,
    ``randomization`` (True, False or a dict of ranges, see
    :class:`~ucpr_gym.envs.randomization.Randomization`), ``sensor_delay_steps``,
    ``robot`` (YAML path or RobotParams), ``success_rms_m``, ``max_error_m``, ``max_slack_s``,
    ``render_mode`` ("rgb_array" or "human"), ``width``, ``height``.

    The reference must be one the nominal robot can run: cable tensions in [T_min, T_max] and
    winch speed and acceleration within limits
    (:func:`~ucpr_gym.envs.arguments.check_reference`, the check of ``ucpr plan``), checked at
    construction for a fixed path (each planner of "random") and at reset for a random path
    (redrawn up to :data:`~ucpr_gym.envs.tracking.references.MAX_PATH_DRAWS` (20) times); else
    ``ValueError`` naming the speed that fits.
    An episode has at most ``MAX_EPISODE_STEPS`` (1,000,000) control steps; ``reward_weights``
    must be finite numbers.

    ## Version History
    - v0: initial release.
    """

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": DEFAULT_CONTROL_HZ}
    _option_keys = ("planner", "path", "randomization")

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
        self.render_mode = check_render_mode(render_mode, self.metadata["render_modes"])
        if planner not in (*METHODS, TOPP, "random"):
            raise ValueError(
                f"planner must be one of {(*METHODS, TOPP, 'random')}, got {planner!r}"
            )
        if planner == TOPP and path == "random":
            raise ValueError(
                "planner='topp' needs a fixed path ('paper' or a path YAML), not path='random' "
                "(its loop duration depends on the path)"
            )
        if action_mode not in ("cartesian", "cable"):
            raise ValueError(f"action_mode must be 'cartesian' or 'cable', got {action_mode!r}")
        self.planner, self.action_mode = planner, action_mode
        self.max_correction_m = check_positive("max_correction_m", max_correction_m)
        self.max_correction_rate_m_s = check_positive(
            "max_correction_rate_m_s", max_correction_rate_m_s
        )
        self.success_rms_m = check_positive("success_rms_m", success_rms_m)
        self.n_loops = positive_int("n_loops", n_loops)
        self.sensor_delay_steps = positive_int(
            "sensor_delay_steps", sensor_delay_steps, allow_zero=True
        )
        self._init_common(
            robot=robot,
            speed=speed,
            control_hz=control_hz,
            lookahead_s=lookahead_s,
            reward_weights_given=reward_weights,
            reward_defaults=REWARD_DEFAULTS,
            tension_safe_n=tension_safe_n,
            max_error_m=max_error_m,
            randomization=randomization,
            max_slack_s=max_slack_s,
        )
        self.references = TrackingReferences(self.nominal, planner, path, self.speed, self.n_loops)
        self.loop_duration_s = self.references.loop_duration_s
        if self.n_loops > MAX_EPISODE_STEPS:
            digits = str(self.n_loops)
            raise ValueError(
                f"n_loops must be an int <= {MAX_EPISODE_STEPS:_} (the most control steps an "
                f"episode may have), got {digits[:20]}{'...' if len(digits) > 20 else ''}"
            )
        slowest = self.n_loops * self.loop_duration_s * self.speed / self.dt / MAX_EPISODE_STEPS
        self.episode_steps = bounded_steps(
            self.n_loops * self.loop_duration_s / self.dt,
            f"speed={self.speed:g}, n_loops={self.n_loops}, control_hz={control_hz}",
            f"speed >= {round_digits(slowest, up=True):g} fits",
        )
        self.references.check_fixed()  # refuse a fixed reference the robot cannot run, now
        self._lookahead_steps = tuple(round(h / self.dt) for h in self.lookahead_s)
        self.task = TrackingTask(
            dt_s=self.dt,
            lookahead_s=self.lookahead_s,
            lookahead_steps=self._lookahead_steps,
            action_mode=self.action_mode,
            max_correction_m=self.max_correction_m,
            max_correction_rate_m_s=self.max_correction_rate_m_s,
            tension_safe_n=self.tension_safe_n,
            weight_n=self._weight_n,
            max_error_m=self.max_error_m,
            max_slack_steps=self.max_slack_steps,
            episode_steps=self.episode_steps,
            loop_duration_s=self.loop_duration_s,
            success_rms_m=self.success_rms_m,
            weights=self.weights,
        )
        self._correction_m = np.zeros(3)
        self._build_sim_and_spaces(3, width, height)

    def action_for_correction(
        self, correction_m: np.ndarray, current_m: np.ndarray | None = None
    ) -> np.ndarray:
        """The action (3,) that moves the correction δ from ``current_m`` (default: the
        env's current δ) to ``correction_m`` in one step, clipped to ±1 where the rate limit
        does not allow it; the env's own scaling then gives ``correction_m`` (within
        ±max_correction_m)."""
        now = self._correction_m if current_m is None else np.asarray(current_m, dtype=float)
        return self.task.action_for_correction(np.asarray(correction_m, dtype=float), now)

    def feedforward_plan(
        self,
        robot: RobotParams | None = None,
        mast_angle_rad: np.ndarray | None = None,
        mast_height_m: np.ndarray | None = None,
        steps: np.ndarray | None = None,
    ) -> FeedforwardPlan:
        """The feedforward of this episode's reference at every control step (``episode_steps
        + 1`` rows; loops after the first repeat the reference), or at the control steps
        ``steps`` only (an int array, one row each): by default for the nominal robot with the
        masts at their nominal state, what the env commands. Given the episode's actual
        ``domain`` (``robot``, mast offsets) it is the privileged feedforward of the
        ``oracle`` baseline, which no deployable controller can know; given an estimate of
        it, that of ``identified_feedforward``."""
        k = np.arange(self.episode_steps + 1) if steps is None else np.atleast_1d(steps)
        times = k * self.dt
        loop_t = self.reference.duration_s
        times = times - loop_t * np.maximum(np.ceil(times / loop_t - 1e-9) - 1, 0)  # in [0, T]
        executor = FeedforwardExecutor(
            self.nominal if robot is None else robot, self.reference, mast_angle_rad, mast_height_m
        )
        return executor.plan(times)

    def winch_command(self, k: np.ndarray | int, correction_m: np.ndarray) -> np.ndarray:
        """The winch commands (..., 3) of control steps ``k`` (..., before the winch vibration)
        for corrections δ (..., 3): the task's :meth:`~TrackingTask.winch_command` on this
        episode's nominal feedforward."""
        return self.task.winch_command(
            self._ff.command_m[k],
            self._cable_vec[k],
            self._ff.cable_length_m[k],
            self._stretch[k],
            correction_m,
        )

    # --- hooks -------------------------------------------------------------------------------

    def _start_episode(self, options: dict[str, Any], rng: np.random.Generator):
        planner = self.references.episode_planner(options, rng)
        path, self.reference = self.references.episode_reference(planner, options.get("path"), rng)
        d = self._sample_domain(options, rng)
        self._ff = self.feedforward_plan()
        self._given = self.reference.scaled_path.sample(self._ff.t_s)[0]
        self._cable_vec = cable_vectors(self.nominal, make_q(self._ff.p_m))  # (N, cable, xyz)
        self._stretch = self._ff.rest_length_m / self._ff.cable_length_m
        steps = np.arange(self.episode_steps + 1)[:, None] + np.array(self._lookahead_steps, int)
        self._ahead = self._ff.p_m[np.minimum(steps, self.episode_steps)]  # (N, lookahead, xyz)
        # Settle at rest for the actual robot holding the nominal start command.
        state = self._settle(d, self._ff.command_m[0], self._ff.p_m[0])
        self._correction_m = np.zeros(3)
        return state, {"planner": planner, "path": path.name, "domain": d.summary()}

    def _reset_info(self, state) -> dict[str, Any]:
        return {
            "measured_error_m": self._readings[-1].p_m - self._ff.p_m[0],
            "correction_m": np.zeros(3),
            "winch_length_m": state.rest_length_m.copy(),
            "p_ref_m": self._ff.p_m[0].copy(),
            "reference_tension_n": self._ff.tension_n[0].copy(),
        }

    def _commands(self, action: np.ndarray, k: int) -> tuple[np.ndarray]:
        """Winch commands for step k from the action (via the task's scaling)."""
        self._correction_m = self.task.next_correction(self._correction_m, action)
        return (self.winch_command(k, self._correction_m),)

    def _sense(self, state, reading, first: bool) -> None:
        self._rest_length = state.rest_length_m
        if first:
            n = self.sensor_delay_steps + 2
            self._readings = deque([reading] * n, maxlen=n)
        else:
            self._readings.append(reading)

    def _observation(self) -> np.ndarray:
        delay = self.sensor_delay_steps
        now, before = self._readings[-1 - delay], self._readings[-2 - delay]
        k, k_obs = self._k, max(self._k - delay, 0)
        p = self._ff.p_m
        return self.task.observation(
            now.p_m,
            before.p_m,
            p[k_obs],
            p[max(k_obs - 1, 0)],
            self._ahead[k],
            now.tension_n,
            self._rest_length,
            self._ff.rest_length_m[k],
            self._prev_action,
            self._correction_m,
            k * self.dt,
        )

    def _reward_terms(self, state, events, action, error_m, rate_n_s, n_slack):
        return self.task.reward_terms(
            error_m, events.tension_min_n, rate_n_s, n_slack, action, self._prev_action
        )

    def _failure(self, events, error_m: float):
        return self.task.terminated(events.overload, self._slack_run, error_m)

    def _info(self, state, events) -> dict[str, Any]:
        k, delay = self._k, self.sensor_delay_steps
        return {
            "slack": bool(np.any(events.slack)),
            "measured_error_m": self._readings[-1 - delay].p_m - self._ff.p_m[k - min(delay, k)],
            "correction_m": self._correction_m.copy(),
            "cable_length_m": state.cable_length_m.copy(),
            "winch_length_m": state.rest_length_m.copy(),
            "reference_cable_length_m": self._ff.cable_length_m[k].copy(),
            "reference_tension_n": self._ff.tension_n[k].copy(),
        }

    def _episode_summary(self, truncated: bool) -> dict[str, Any]:
        rms = float(np.sqrt(self._sq_err / self._k))
        success = self.task.is_success(truncated, self._slack_steps, rms)
        return {"rms_tracking_error_m": rms, "is_success": bool(success)}
