"""Per-sub-env episode data of the ``UCPR-v0`` vector env: reference, domain, sensors, counters.

Each sub-env starts its episode as ``UcprTrackingEnv.reset`` does, drawing from its own
``np_random`` in the same order: the planner (``"random"``), the path (``"random"``), the
domain, then one sensor reading. The feedforward plans of a fixed path are computed once per
planner and shared. A sub-env's sensor noise for the whole episode is drawn at its reset in
one call (a Generator's normal stream does not depend on how it is split into calls); the
Generator is rewound to what the single env would have consumed before the next episode.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ucpr_gym.batched.physics import BatchedUcpr, BatchState
from ucpr_gym.batched.statics import equilibrium_positions
from ucpr_gym.envs import episode
from ucpr_gym.envs.randomization import EpisodeDomain, Randomization
from ucpr_gym.envs.tracking.env import UcprTrackingEnv
from ucpr_gym.model.kinematics import cable_vectors, make_q
from ucpr_gym.model.statics import equilibrium_position
from ucpr_gym.planning.paths.reference import METHODS, Reference
from ucpr_gym.planning.paths.segments import PiecewisePath, load_path_arg
from ucpr_gym.settings import SensorParams
from ucpr_gym.sim import FeedforwardExecutor

__all__ = ["TrackingEpisodes", "sensor_sigmas"]


def sensor_sigmas(sensors: SensorParams) -> tuple[float, float, float, float]:
    """Noise standard deviations of one episode's sensors, in channel order: tension (N),
    position (m), mast angle (rad), mast height (m)."""
    return (
        sensors.tension_noise_n,
        sensors.position_noise_m,
        sensors.mast_angle_noise_rad,
        sensors.mast_height_noise_m,
    )


#: Columns of a plan row (one control step of the feedforward).
_COLS = {
    "p": slice(0, 3),
    "rest": slice(3, 6),
    "command": slice(6, 9),
    "cable_length": slice(9, 12),
    "stretch": slice(12, 15),
    "tension": slice(15, 18),
    "given": slice(18, 21),
    "cable_vec": slice(21, 30),
}
_N_CHANNELS = 4  # sensor channels drawn per reading: tension, position, mast angle, height


class TrackingEpisodes:
    """Episode state of N sub-envs of ``UCPR-v0`` (arrays with a leading N axis)."""

    def __init__(self, env: UcprTrackingEnv, num_envs: int):
        self.env = env
        n = self.n = num_envs
        self.steps = env.episode_steps
        self.delay = env.sensor_delay_steps
        self.depth = self.delay + 2
        self.bank = np.zeros((0, self.steps + 1, 30))
        self._plan_slots: dict[tuple[str, int], int] = {}
        self.slot = np.zeros(n, dtype=np.intp)
        self._own_slot = np.full(n, -1, dtype=np.intp)
        self.k = np.zeros(n, dtype=np.int64)
        self.slack_run = np.zeros(n, dtype=np.int64)
        self.slack_steps = np.zeros(n, dtype=np.int64)
        self.sq_err = np.zeros(n)
        self.prev_action = np.zeros((n, 3))
        self.prev_tension = np.zeros((n, 3))
        self.correction = np.zeros((n, 3))
        self.rest_length = np.zeros((n, 3))
        self.sigma = np.zeros((n, _N_CHANNELS))
        self.vib_amp, self.vib_freq, self.vib_phase = np.zeros((3, n, 3))
        self.noise = np.zeros((n, self.steps, _N_CHANNELS, 3))
        self._noise_rng: list[tuple[np.random.Generator, dict] | None] = [None] * n
        self.meas_p = np.zeros((n, self.depth, 3))
        self.meas_t = np.zeros((n, self.depth, 3))
        self.ptr = 0
        self.planner = np.full(n, None, dtype=object)
        self.path = np.full(n, None, dtype=object)
        self.domains: list[EpisodeDomain | None] = [None] * n
        self._rows = np.arange(n)

    # --- reset -------------------------------------------------------------------------------

    def check_options(self, options: dict[str, Any]) -> None:
        """Raise (changing nothing) on options the single env's reset would refuse."""
        env = self.env
        unknown = sorted(set(options) - set(env._option_keys))
        if unknown:
            raise ValueError(f"unknown reset option(s) {unknown}; valid: {list(env._option_keys)}")
        planner = options.get("planner", env.planner)
        if planner != "random":
            env.references.episode_planner({"planner": planner}, None)  # raises as the single env
        if options.get("path") is not None:
            path = options["path"]
            options["path"] = path = (
                path if isinstance(path, PiecewisePath) else load_path_arg(path)
            )
            for method in METHODS if planner == "random" else (planner,):
                env.references.episode_reference(method, path, None)  # the single env's checks
        if "randomization" in options:
            options["randomization"] = Randomization.from_config(options["randomization"])

    def start(
        self, i: int, rng: np.random.Generator, options: dict[str, Any], physics: BatchedUcpr
    ) -> None:
        """Start sub-env ``i``'s episode: draw as ``UcprTrackingEnv.reset`` up to its first
        sensor reading (which :meth:`first_readings` draws); :meth:`settle` then places it."""
        env = self.env
        saved = self._noise_rng[i]
        if saved is not None and saved[0] is rng:  # rewind: the single env drew k readings
            rng.bit_generator.state = saved[1]
            rng.standard_normal(_N_CHANNELS * 3 * int(self.k[i]))
        self._noise_rng[i] = None
        planner = env.references.episode_planner(options, rng)
        path, reference = env.references.episode_reference(planner, options.get("path"), rng)
        rand = options.get("randomization", env.randomization)
        d = rand.sample(env.nominal, SensorParams(), rng)
        slot = self._plan_slot(i, planner, path, reference)
        physics.place_masts(i, d.robot, d.mast_angle_offset_rad, d.mast_height_offset_m)
        self.slot[i] = slot
        self.domains[i] = d
        self.sigma[i] = sensor_sigmas(d.sensors)
        self.vib_amp[i], self.vib_freq[i] = d.vibration_amplitude_m, d.vibration_freq_hz
        self.vib_phase[i] = d.vibration_phase_rad
        self.planner[i], self.path[i] = planner, path.name
        self.k[i] = self.slack_run[i] = self.slack_steps[i] = 0
        self.sq_err[i] = 0.0
        self.prev_action[i] = self.correction[i] = 0.0

    def settle(self, idx: np.ndarray, physics: BatchedUcpr) -> None:
        """Reset the robots ``idx`` (started by :meth:`start`) at rest where they hang on the
        nominal start command, as the single env's ``_settle`` (one batched Newton solve;
        the single env's solver where it does not converge)."""
        row0 = self.bank[self.slot[idx], 0]
        command, guess = row0[:, _COLS["command"]], row0[:, _COLS["p"]]
        robots = [self.domains[i].robot for i in idx]
        ea = np.array([[r.cable.stiffness_ea_n] for r in robots])
        weight = np.array([r.end_effector_mass_kg * r.gravity_m_s2 for r in robots])
        p0, ok = equilibrium_positions(physics.pulley_minus_offset(idx), command, ea, weight, guess)
        for j, i in enumerate(idx):
            d = self.domains[i]
            ang, hgt = d.mast_angle_offset_rad, d.mast_height_offset_m
            p = p0[j] if ok[j] else equilibrium_position(d.robot, command[j], guess[j], ang, hgt)
            physics.reset_one(i, d.robot, p, ang, hgt)

    def _plan_slot(self, i: int, planner: str, path: PiecewisePath, reference: Reference) -> int:
        """The bank row of the feedforward plan of ``planner`` on ``path``."""
        shared = path is self.env.references.fixed_path
        key = (planner, id(path))
        if shared and key in self._plan_slots:
            return self._plan_slots[key]
        plan = self._plan(reference)
        if shared:
            slot = len(self.bank)
            self.bank = np.concatenate([self.bank, plan[None]])
            self._plan_slots[key] = slot
            return slot
        if self._own_slot[i] < 0:
            self._own_slot[i] = len(self.bank)
            self.bank = np.concatenate([self.bank, plan[None]])
        else:
            self.bank[self._own_slot[i]] = plan
        return int(self._own_slot[i])

    def _plan(self, reference: Reference) -> np.ndarray:
        """Feedforward rows (steps + 1, 30) of the nominal robot, as the single env plans."""
        env = self.env
        times = np.arange(self.steps + 1) * env.dt
        loop_t = reference.duration_s
        times = times - loop_t * np.maximum(np.ceil(times / loop_t - 1e-9) - 1, 0)
        ff = FeedforwardExecutor(env.nominal, reference).plan(times)
        given = reference.scaled_path.sample(times)[0]
        vec = cable_vectors(env.nominal, make_q(ff.p_m))
        stretch = ff.rest_length_m / ff.cable_length_m
        cols = (ff.p_m, ff.rest_length_m, ff.command_m, ff.cable_length_m, stretch, ff.tension_n)
        return np.concatenate([*cols, given, vec.reshape(len(times), 9)], axis=1)

    def first_readings(
        self, mask: np.ndarray, state: BatchState, rngs: list[np.random.Generator]
    ) -> dict[str, Any]:
        """The reset sensor readings of the sub-envs in ``mask`` (and their episode's noise);
        returns the reset info of every sub-env (rows outside ``mask`` are unused)."""
        per_reading = _N_CHANNELS * 3
        for i in np.flatnonzero(mask):
            rng = rngs[i]
            z = rng.standard_normal(per_reading).reshape(_N_CHANNELS, 3)
            self._noise_rng[i] = (rng, rng.bit_generator.state)
            self.noise[i] = rng.standard_normal(per_reading * self.steps).reshape(
                self.steps, _N_CHANNELS, 3
            )
            self.meas_t[i] = state.tension_n[i] + self.sigma[i, 0] * z[0]
            self.meas_p[i] = state.p_m[i] + self.sigma[i, 1] * z[1]
        self.prev_tension = np.where(mask[:, None], state.tension_n, self.prev_tension)
        self.rest_length = np.where(mask[:, None], state.rest_length_m, self.rest_length)
        row = self.row_at(self.k)
        domains = [d.summary() if m else None for d, m in zip(self.domains, mask, strict=True)]
        d0 = next(d for d in domains if d is not None)
        domain = {
            key: np.array([(d or d0)[key] for d in domains], dtype=type(d0[key]))
            if not isinstance(d0[key], np.ndarray)
            else np.array([(d or d0)[key] for d in domains])
            for key in d0
        }
        return {
            "planner": self.planner.copy(),
            "path": self.path.copy(),
            "domain": domain,
            "measured_error_m": self.meas_p[:, self.ptr] - row[:, _COLS["p"]],
            "correction_m": np.zeros((self.n, 3)),
            "winch_length_m": state.rest_length_m,
            "p_ref_m": row[:, _COLS["p"]],
            "reference_tension_n": row[:, _COLS["tension"]],
        }

    # --- stepping ----------------------------------------------------------------------------

    def row_at(self, k: np.ndarray) -> np.ndarray:
        return self.bank[self.slot, k]

    def row(self, name: str) -> np.ndarray:
        """The plan's ``name`` columns at each sub-env's current step (N, ·)."""
        return self._row[:, _COLS[name]]

    def commands(self, action: np.ndarray) -> np.ndarray:
        """Winch commands (N, 3) for the next step (advances k, like the single env's step)."""
        task = self.env.task
        self.k += 1
        k = self.k
        self._row = row = self.row_at(k)
        self.correction = task.next_correction(self.correction, action)
        winch = task.winch_command(
            row[:, _COLS["command"]],
            row[:, _COLS["cable_vec"]].reshape(self.n, 3, 3),
            row[:, _COLS["cable_length"]],
            row[:, _COLS["stretch"]],
            self.correction,
        )
        t = (k * self.env.dt)[:, None]
        return winch + self.vib_amp * np.sin(2 * np.pi * self.vib_freq * t + self.vib_phase)

    def sense(self, state: BatchState) -> None:
        """This step's sensor readings (noise drawn at reset) into the delay line."""
        z = self.noise[self._rows, self.k - 1]
        self.ptr = (self.ptr + 1) % self.depth
        self.meas_t[:, self.ptr] = state.tension_n + self.sigma[:, 0:1] * z[:, 0]
        self.meas_p[:, self.ptr] = state.p_m + self.sigma[:, 1:2] * z[:, 1]
        self.rest_length = state.rest_length_m

    def observation(self, task: Any, action: np.ndarray | None) -> np.ndarray:
        """The single env's observation (the task's function) of every sub-env."""
        now = (self.ptr - self.delay) % self.depth
        before = (now - 1) % self.depth
        k = self.k
        k_obs = np.maximum(k - self.delay, 0)
        p = _COLS["p"]
        bank, slot = self.bank, self.slot
        ahead = np.minimum(k[:, None] + np.array(self.env._lookahead_steps), self.steps)
        return task.observation(
            self.meas_p[:, now],
            self.meas_p[:, before],
            bank[slot, k_obs, p],
            bank[slot, np.maximum(k_obs - 1, 0), p],
            bank[slot[:, None], ahead, p],
            self.meas_t[:, now],
            self.rest_length,
            bank[slot, k, _COLS["rest"]],
            self.prev_action if action is None else action,
            self.correction,
            k * self.env.dt,
        )

    def step_info(self, state, events, err, rate, n_slack, terms) -> dict[str, Any]:
        """The single env's step info of every sub-env, as batch arrays."""
        k, delay = self.k, self.delay
        row = self._row
        now = (self.ptr - delay) % self.depth
        p_ref_meas = self.bank[self.slot, k - np.minimum(delay, k), _COLS["p"]]
        return {
            "tracking_error_m": err,
            "path_error_m": episode.tracking_error(state.p_m, row[:, _COLS["given"]]),
            "tensions_n": state.tension_n,
            "tension_rate_n_s": rate,
            "n_slack": n_slack.astype(np.int64),
            "overload": np.any(events.overload, axis=1),
            "reward_terms": {name: np.asarray(v, dtype=np.float64) for name, v in terms.items()},
            "t_s": k * self.env.dt,
            "p_m": state.p_m,
            "p_ref_m": row[:, _COLS["p"]],
            "slack": np.any(events.slack, axis=1),
            "measured_error_m": self.meas_p[:, now] - p_ref_meas,
            "correction_m": self.correction.copy(),
            "cable_length_m": state.cable_length_m,
            "winch_length_m": state.rest_length_m,
            "reference_cable_length_m": row[:, _COLS["cable_length"]],
            "reference_tension_n": row[:, _COLS["tension"]],
        }

    def summary(self, truncated: np.ndarray) -> dict[str, Any]:
        """The single env's end-of-episode info (RMS error, success) of every sub-env."""
        rms = np.sqrt(self.sq_err / np.maximum(self.k, 1))
        return {
            "rms_tracking_error_m": rms,
            "is_success": np.asarray(self.env.task.is_success(truncated, self.slack_steps, rms)),
        }
