"""``UCPR-Masts-v0``: move the masts so the cables clear obstacles while the end-effector tracks."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from gymnasium.utils import EzPickle

from ucpr_gym.checks import check_positive
from ucpr_gym.control.feedforward import FeedforwardExecutor
from ucpr_gym.envs.arguments import (
    MAX_EPISODE_STEPS,
    bounded_steps,
    check_reference,
    check_render_mode,
    positive_int,
    round_digits,
)
from ucpr_gym.envs.base import UcprEnvBase
from ucpr_gym.envs.masts.feedforward import MastFeedforward, obstacle_features
from ucpr_gym.envs.masts.task_v0 import REWARD_DEFAULTS, MastsTask
from ucpr_gym.envs.randomization import Randomization
from ucpr_gym.geometry import Obstacle
from ucpr_gym.laws.mast_limits import MastLimits
from ucpr_gym.masts.scenarios import ScenarioGenerator, obstacles_from_config
from ucpr_gym.params import RobotParams
from ucpr_gym.planning.paths.reference import Reference
from ucpr_gym.planning.paths.segments import load_path_arg

__all__ = ["DEFAULT_MAST_SPEED", "UcprMastsEnv"]

DEFAULT_MAST_SPEED = 4.0


class UcprMastsEnv(UcprEnvBase, EzPickle):
    """Reconfigure the masts so that no cable touches an obstacle (``UCPR-Masts-v0``).

    ## Description
    The end-effector follows the paper's loop (quintic plan) at ``speed``; 1 to
    ``max_obstacles`` floor-standing boxes and cylinders stand between the masts and the path
    (:mod:`ucpr_gym.masts.scenarios`: each is hit by a cable with the masts fixed, and the
    scripted mast planner solves every layout). The agent moves the three mast angles and
    heights; the winch commands follow automatically (inverse kinematics of the reference with
    the mast state the encoders measure, pre-stretch ``L0 = L/(1+T/EA)`` with the
    inverse-dynamics tension at that mast state, winch-lag compensation), so the end-effector
    keeps tracking while the masts move. Domain randomisation as in ``UCPR-v0``.

    ## Action Space
    ``Box(-1, 1, (6,), float32)``: mast angle (3) and height (3) *targets*, scaled linearly to
    the travel (±30°, ±0.2 m by default; 0 = nominal) only by
    :func:`~ucpr_gym.envs.masts.task_v0.targets_from_action` (:meth:`action_for_targets`
    inverts it, for scripted policies). Targets, not
    rates: the simulator's set-points move to them rate- and acceleration-limited (0.5 rad/s,
    2 rad/s²; 0.05 m/s, 0.5 m/s²), so a jumping target never makes a pulley jump, the decision
    the task asks for is a configuration, and zero is the fixed-mast baseline. Neighbouring
    masts stay ≥ 60° apart by the travel limits alone (nominally 120°, ±30° each), so masts
    cannot collide. Finite out-of-range actions are clipped; NaN/inf or a wrong shape raise.

    ## Observation Space
    ``Box(-10, 10, (32 + 3·len(lookahead_s) + 10·max_obstacles,), float32)``, clipped to ±10.

    | group | entries | meaning | scale |
    |---|---|---|---|
    | ``p`` | 3 | measured end-effector position | / 0.2 m |
    | ``err`` | 3 | measured tracking error | / 5 mm |
    | ``lookahead_<h>s`` | 3 each | ``p_ref(t + h) − p_meas`` | / 0.1 m |
    | ``mast`` | 6 | measured mast angles, heights | / travel |
    | ``mast_rate`` | 6 | their rates | / rate limit |
    | ``prev_action`` | 6 | previous action (targets) | 1 |
    | ``obstacle_<j>`` | 10 each | mask, centre − p_meas, half size, box, cos 2ψ, sin 2ψ | ¹ |
    | ``clearance`` | 3 | per-cable clearance (min over obstacles) | / 0.1 m, ≤ 10 |
    | ``tension`` | 3 | measured tensions | / (m_e g) |
    | ``phase`` | 2 | loop phase sin, cos | 1 |

    ¹ centre / 0.5 m, half size / 0.2 m, the rest 1; ``j`` = 0 … max_obstacles − 1 (rows of
    missing obstacles are zero). In this order; ``env.unwrapped.observation_names`` names
    every entry (``p_x``, ``mast_angle_1``, ``obstacle_0_dx``, ...) and
    ``env.unwrapped.observation_slices`` maps each group to its slice; both come from
    :func:`~ucpr_gym.envs.masts.task_v0.masts_layout`, which the observation code uses.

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
    Truncated after the loop (``80 s / speed · control_hz`` steps: 1000 by default; the
    id has no fixed ``max_episode_steps``, ``env.spec.max_episode_steps`` reports this one).
    Terminated on a collision (``terminate_on_collision``), cable overload, slack lasting
    ``max_slack_s`` or a tracking error above ``max_error_m``.

    ## Arguments
    ``speed``, ``control_hz``, ``max_obstacles``, ``lookahead_s``, ``reward_weights``,
    ``safe_clearance_m``, ``tension_safe_n``, ``terminate_on_collision``, ``randomization``,
    ``robot``, ``path`` ("paper" or a YAML path), ``planner`` (reference profile),
    ``max_error_m``, ``max_slack_s``, ``render_mode``, ``width``, ``height``. As for
    ``UCPR-v0``, a reference the nominal robot cannot run (tension and winch check, masts
    nominal), more than 1,000,000 control steps or non-finite ``reward_weights`` raise
    ``ValueError``.

    ## Version History
    - v0: initial release.
    """

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 50}
    _option_keys = ("obstacles", "randomization")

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
        self.render_mode = check_render_mode(render_mode, self.metadata["render_modes"])
        self.max_obstacles = positive_int("max_obstacles", max_obstacles)
        self.safe_clearance_m = check_positive("safe_clearance_m", safe_clearance_m)
        self.terminate_on_collision = bool(terminate_on_collision)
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
        self.reference = Reference(load_path_arg(path), planner, self.speed)
        per_speed = self.reference.duration_s * self.speed / self.dt
        self.episode_steps = bounded_steps(
            self.reference.duration_s / self.dt,
            f"speed={self.speed:g}, control_hz={control_hz}",
            f"speed >= {round_digits(per_speed / MAX_EPISODE_STEPS, up=True):g} fits",
        )
        check_reference(self.reference, self.nominal)
        times = np.minimum(np.arange(self.episode_steps + 1) * self.dt, self.reference.duration_s)
        self._ff = FeedforwardExecutor(self.nominal, self.reference).plan(times)
        self._acc = self.reference.sample(times)[2]
        self._given = self.reference.scaled_path.sample(times)[0]
        self.generator = ScenarioGenerator(
            self.nominal,
            self._ff.p_m,
            self._acc,
            self.dt,
            n_obstacles=(1, self.max_obstacles),
            planner_kwargs={"actuators": self.sim_params.actuators},
        )
        self.limits = MastLimits.from_params(self.nominal, self.sim_params.actuators)
        self._lookahead_steps = tuple(round(h / self.dt) for h in self.lookahead_s)
        steps = np.arange(self.episode_steps + 1)[:, None] + np.array(self._lookahead_steps, int)
        self._ahead = self._ff.p_m[np.minimum(steps, self.episode_steps)]  # (N, lookahead, xyz)
        self._feedforward = MastFeedforward(
            self.nominal, self._ff, self._acc, self.dt, self.limits, self.sim_params.physics_dt_s
        )
        self.task = MastsTask(
            dt_s=self.dt,
            lookahead_s=self.lookahead_s,
            lookahead_steps=self._lookahead_steps,
            max_obstacles=self.max_obstacles,
            mast_low=self.limits.low,
            mast_high=self.limits.high,
            mast_rate=self.limits.rate,
            safe_clearance_m=self.safe_clearance_m,
            tension_safe_n=self.tension_safe_n,
            weight_n=self._weight_n,
            max_error_m=self.max_error_m,
            max_slack_steps=self.max_slack_steps,
            episode_steps=self.episode_steps,
            terminate_on_collision=self.terminate_on_collision,
            weights=self.weights,
        )
        self._effort_scale = self.task.effort_scale
        self._build_sim_and_spaces(6, width, height)

    def action_for_targets(self, targets: np.ndarray) -> np.ndarray:
        """The action (6,) whose mast targets (model coordinates, θ1..3, H1..3) are
        ``targets``: the inverse of the env's scaling, in [−1, 1] within the travel."""
        return self.task.action_for_targets(np.asarray(targets, dtype=float))

    # --- the episode's obstacles -------------------------------------------------------------

    def given_obstacles(self, config: Sequence[Any]) -> tuple[Obstacle, ...]:
        """The layout of ``options["obstacles"]`` (Obstacle objects or their dicts), refused
        (ValueError) if it has more obstacles than the env takes."""
        obstacles = obstacles_from_config(config)
        if len(obstacles) > self.max_obstacles:
            raise ValueError(
                f"options['obstacles'] has {len(obstacles)} obstacles; {self._obstacle_limit()}"
            )
        return obstacles

    def _obstacle_limit(self) -> str:
        """How :meth:`given_obstacles` states the most obstacles the env takes."""
        return f"this env observes at most max_obstacles={self.max_obstacles}"

    def _episode_obstacles(self, options: dict[str, Any], rng: np.random.Generator):
        """The episode's layout: ``options["obstacles"]`` or the generator's."""
        if "obstacles" in options:
            return self.given_obstacles(options["obstacles"])
        return self.generator.sample(rng).obstacles

    # --- hooks -------------------------------------------------------------------------------

    def _start_episode(self, options: dict[str, Any], rng: np.random.Generator):
        self.obstacles = obstacles = self._episode_obstacles(options, rng)
        d = self._sample_domain(options, rng)
        self._mast_offset = np.concatenate([d.mast_angle_offset_rad, d.mast_height_offset_m])
        self._sim.set_obstacles(obstacles)
        state = self._settle(d, self._ff.command_m[0], self._ff.p_m[0])
        self._feedforward.reset()
        self._obs_features = obstacle_features(obstacles, self.max_obstacles)
        self._collided = False
        return state, {"obstacles": obstacles, "t_s": 0.0, "k": 0, "domain": d.summary()}

    def _reset_info(self, state) -> dict[str, Any]:
        return {"mast_measured": self._masts.copy()}

    def _commands(self, action: np.ndarray, k: int) -> tuple[np.ndarray, ...]:
        """Winch commands and mast set-points for step k from the action."""
        self._target = target = self.task.targets(action)
        cmd = self._feedforward.command(k, target, self._masts)
        sim_target = self.task.sim_targets(target, self._mast_offset)
        return cmd, sim_target[:3], sim_target[3:]

    def _sense(self, state, reading, first: bool) -> None:
        self._reading = reading
        masts = self.task.measured_masts(
            np.concatenate([reading.mast_angle_rad, reading.mast_height_m]), self._mast_offset
        )
        true_masts = np.concatenate([state.mast_angle_rad, state.mast_height_m])
        self._update_clearance(state, first)
        if first:
            self._masts, self._prev_masts = masts, masts.copy()
            self._true_masts = true_masts
            return
        self._prev_masts, self._masts = self._masts, masts
        self._motion, self._true_masts = true_masts - self._true_masts, true_masts
        self._collided = self._collided or self._n_coll > 0

    def _update_clearance(self, state, first: bool) -> None:
        """The cable-obstacle clearance of ``state``: ``_clear`` (per cable and obstacle),
        ``_min_clear`` (the smallest) and ``_n_coll`` (cables touching an obstacle)."""
        self._clear = self._sim.clearance(state)
        self._min_clear = float(self._clear.min_distance_m.min())
        self._n_coll = int(np.count_nonzero(self._clear.colliding))

    def _observation(self) -> np.ndarray:
        r, k = self._reading, self._k
        return self.task.observation(
            r.p_m,
            self._ff.p_m[k],
            self._ahead[k],
            self._masts,
            self._prev_masts,
            self._prev_action,
            self._obs_features,
            self._clear.min_distance_m,
            r.tension_n,
            k,
        )

    def _reward_terms(self, state, events, action, error_m, rate_n_s, n_slack):
        return self.task.reward_terms(
            self._min_clear,
            self._n_coll,
            error_m,
            events.tension_min_n,
            self._motion,
        )

    def _failure(self, events, error_m: float):
        return self.task.terminated(events.overload, self._slack_run, error_m, self._n_coll)

    def _info(self, state, events) -> dict[str, Any]:
        return {
            "min_clearance_m": self._min_clear,
            "n_collisions": self._n_coll,
            "cable_clearance_m": self._clear.min_distance_m.copy(),
            "mast_motion": self._motion,
            "tension_margin_n": float(
                events.tension_min_n.min() - self.nominal.cable.tension_min_n
            ),
            "k": self._k,
            "mast_measured": self._masts.copy(),
            "mast_target": self._target,
        }

    def _episode_summary(self, truncated: bool) -> dict[str, Any]:
        success = self.task.is_success(truncated, self._collided, self._slack_steps)
        return {"is_success": bool(success)}
