"""Online identification of the episode's draw for ``UCPR-v0``, and the feedforward planned on
it (the ``identified_feedforward`` baseline).

The ``oracle`` (:mod:`ucpr_gym.baselines.oracle`) plans the feedforward for the episode's true
draw; this baseline plans the same feedforward, every control step, for the draw as estimated
so far from what a deployable controller reads: the nominal model, the plan, the winch
commands it sent, the winch encoders (rest lengths) and the delayed, noisy motion capture.
It is RMA's structure (Kumar et al., 2021: a policy conditioned on the episode's parameters
and an adaptation module that estimates them from the history) with both parts scripted —
the policy is the oracle's planner, the adaptation module least squares on the model:

- **mast offsets and stretch share**: the recursive least squares of ``calibrating_cascade``
  (:class:`~ucpr_gym.baselines.calibration.MastOffsetEstimator`, the randomisation's ranges as
  its prior); the mean stretch share sets the planned cable stiffness (payload nominal);
- **winch lag** (:class:`LagEstimator`): each control step the encoders' rest lengths are
  predicted from the last reading and the commands sent, through the winch law
  (:func:`~ucpr_gym.laws.winch.winch_step`, the command ramped over the substeps as the
  simulator does), for every lag of a grid; the lag with the least squared error so far;
- **winch vibration** (:class:`VibrationEstimator`): what the lag model leaves unexplained in
  each encoder is the vibration added to that winch's command, seen through the same law; a
  sinusoid fitted by least squares per frequency of a grid over the randomisation's range,
  refined around the best, used once it explains :data:`MIN_EXPLAINED` of the residual.

It reads nothing of the draw. It needs the env it acts on for the reference, the nominal model
and its own winch commands (``env.winch_command``), so, like the oracle, it runs on a single
env (not the batched backend). What each part is worth, and how it was chosen:
``docs/results/baselines.md``.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from ucpr_gym.baselines.calibration import MastOffsetEstimator
from ucpr_gym.baselines.oracle import oracle_corrections
from ucpr_gym.envs.randomization import EpisodeDomain
from ucpr_gym.envs.tracking.task import action_for_correction
from ucpr_gym.laws.winch import winch_step
from ucpr_gym.params import WinchParams
from ucpr_gym.settings import SensorParams

__all__ = [
    "IdentifiedFeedforward",
    "LagEstimator",
    "VibrationEstimator",
    "vibration_band_hz",
    "winch_response_m",
]

#: The lags :class:`LagEstimator` chooses from, as multiples of the nominal lag (the default
#: randomisation draws 0.5–2; the grid reaches beyond it so that an end is never chosen only
#: because the truth lies outside). Log-spaced, 0.9 % apart.
LAG_GRID = np.geomspace(0.4, 2.5, 211)
#: The coarse frequency grid step of :class:`VibrationEstimator` (Hz) and the fine grid's
#: half-width and step around the coarse peak.
COARSE_STEP_HZ = 0.01
FINE_HALF_WIDTH_HZ = 0.01
FINE_STEP_HZ = 0.00025
#: A winch's fitted sinusoid is used once it explains this share of its encoder residual
#: (below it, the winch is taken not to vibrate) and after :data:`MIN_VIBRATION_STEPS`.
MIN_EXPLAINED = 0.5
MIN_VIBRATION_STEPS = 10
#: The vibration fit is refined every this many control steps (the sinusoid it holds in
#: between runs on: the refinement over the stored residuals is most of the baseline's work).
REFIT_EVERY_STEPS = 5
#: The command (m) :meth:`VibrationEstimator.weights` probes the winch law with: a vibration's
#: size, so that the drum rate stays far below its limit.
_PROBE_M = 1e-4


def winch_response_m(
    rest_m: np.ndarray,
    command_before_m: np.ndarray,
    command_m: np.ndarray,
    lag_s: np.ndarray | float,
    winch: WinchParams,
    dt_s: float,
    n_substeps: int,
) -> np.ndarray:
    """The rest lengths after one control step of ``n_substeps`` substeps of the winch law from
    ``rest_m``, the command ramped linearly from ``command_before_m`` to ``command_m`` (the
    simulator's first-order hold). The drum rate is taken as the law's demand ``(c − L0)/τ`` at
    every substep, which is the law away from its rate and acceleration limits. Broadcasts:
    ``lag_s`` (G, 1) gives (G, 3) for G lags."""
    sub_dt = dt_s / n_substeps
    lag = np.asarray(lag_s, dtype=float)
    l0 = np.asarray(rest_m, dtype=float)
    c0, c1 = np.asarray(command_before_m, dtype=float), np.asarray(command_m, dtype=float)
    for j in range(n_substeps):
        c = c0 + (j + 1) / n_substeps * (c1 - c0)
        demand = (c - l0) / np.maximum(lag, sub_dt)
        l0, _ = winch_step(l0, demand, c, winch.rate_max_m_s, winch.accel_max_m_s2, lag, sub_dt)
    return l0


def vibration_band_hz(freq_range_hz: tuple[float, float], dt_s: float) -> tuple[float, float]:
    """The frequencies (Hz) to fit a vibration drawn from ``freq_range_hz`` at the control
    period ``dt_s``: the range itself when it lies below the Nyquist frequency 1/(2 dt), else
    the whole band below it (where the sampled vibration is aliased to), one coarse step from
    either end."""
    nyquist = 0.5 / dt_s
    lo, hi = (float(f) for f in freq_range_hz)
    if 0 < lo and hi < nyquist:
        return lo, hi
    return COARSE_STEP_HZ, nyquist - COARSE_STEP_HZ


class LagEstimator:
    """Least-squares estimate of the winch lag τ (shared by the three winches) from the
    encoders (module docstring).

    :meth:`update` takes one control step: the encoders' rest lengths before and after it and
    the commands sent at its start and end. Every lag of :data:`LAG_GRID` × the nominal lag
    predicts the rest lengths after it (:func:`winch_response_m`); :attr:`lag_s` is the lag
    with the least squared error summed over the steps so far (the vibration the controller
    does not know is part of that error).
    """

    def __init__(self, winch: WinchParams, dt_s: float, n_substeps: int):
        if not (winch.lag_s > 0 and dt_s > 0) or n_substeps < 1:
            raise ValueError(
                f"the nominal lag and dt_s must be > 0 and n_substeps >= 1, got "
                f"{winch.lag_s!r}, {dt_s!r}, {n_substeps!r}"
            )
        self.winch, self.dt_s, self.n_substeps = winch, float(dt_s), int(n_substeps)
        self.lags_s = winch.lag_s * LAG_GRID
        self.sse = np.zeros(len(LAG_GRID))
        #: The estimate before the last :meth:`update` and its prediction of that step's rest
        #: lengths (3,): what the lag model, as it stood, left unexplained is the vibration.
        self.prior_lag_s, self.prior_prediction_m = self.lag_s, np.zeros(3)

    def update(
        self,
        rest_before_m: np.ndarray,
        command_before_m: np.ndarray,
        command_m: np.ndarray,
        rest_after_m: np.ndarray,
    ) -> float:
        """Add one control step (each (3,)); returns the new estimate (s)."""
        best = int(np.argmin(self.sse))
        predicted = winch_response_m(
            rest_before_m,
            command_before_m,
            command_m,
            self.lags_s[:, None],
            self.winch,
            self.dt_s,
            self.n_substeps,
        )
        self.prior_lag_s, self.prior_prediction_m = float(self.lags_s[best]), predicted[best]
        self.sse += np.sum((predicted - np.asarray(rest_after_m, dtype=float)) ** 2, axis=-1)
        return self.lag_s

    @property
    def lag_s(self) -> float:
        return float(self.lags_s[int(np.argmin(self.sse))])


class VibrationEstimator:
    """Least-squares fit of each winch's vibration ``A sin(2π f t + φ)`` (module docstring).

    The env adds the vibration at control step k, v_k, to that step's winch command, so what
    the lag model leaves unexplained after step k is r_k = α v_{k−1} + β v_k, with α and β
    the law's response to a unit command at the ramp's start and end (:meth:`weights`). For a
    frequency f, v_k = a sin ωk + b cos ωk (ω = 2π f dt) makes r_k linear in (a, b): each
    frequency of a grid over ``freq_range_hz`` is a 2-parameter least squares, solved from
    running sums; the best is refined on a fine grid around it from the stored residuals.
    """

    def __init__(
        self,
        winch: WinchParams,
        dt_s: float,
        n_substeps: int,
        freq_range_hz: tuple[float, float],
    ):
        lo, hi = (float(f) for f in freq_range_hz)
        if not 0 < lo <= hi < 0.5 / dt_s:
            raise ValueError(
                f"freq_range_hz must lie in (0, {0.5 / dt_s:g}) Hz (below the control rate's "
                f"Nyquist frequency) with low <= high, got {freq_range_hz!r}"
            )
        self.winch, self.dt_s, self.n_substeps = winch, float(dt_s), int(n_substeps)
        self.freqs_hz = np.arange(lo, hi + 0.5 * COARSE_STEP_HZ, COARSE_STEP_HZ)
        self._omega = 2 * np.pi * self.freqs_hz * self.dt_s
        m = len(self.freqs_hz)
        self._gram = np.zeros((m, 3))  # Σ S², Σ C², Σ SC per frequency
        self._proj = np.zeros((m, 2, 3))  # Σ S r, Σ C r per frequency and winch
        self._rr = np.zeros(3)
        self._rows: list[tuple[int, float, float, np.ndarray]] = []  # k, α, β, r_k
        self._weights: dict[float, tuple[float, float]] = {}  # by lag: the lag is a grid point

    def weights(self, lag_s: float) -> tuple[float, float]:
        """(α, β): the rest length's response after one control step to a command at the
        ramp's start and at its end, per metre (from rest, through :func:`winch_response_m`,
        with a command of :data:`_PROBE_M`, far inside the rate limit)."""
        if lag_s not in self._weights:
            args = (lag_s, self.winch, self.dt_s, self.n_substeps)
            zero, probe = np.zeros(1), np.full(1, _PROBE_M)
            alpha = winch_response_m(zero, probe, zero, *args)[0] / _PROBE_M
            beta = winch_response_m(zero, zero, probe, *args)[0] / _PROBE_M
            self._weights[lag_s] = float(alpha), float(beta)
        return self._weights[lag_s]

    def update(self, k: int, residual_m: np.ndarray, lag_s: float) -> None:
        """Add the residual r_k (3,) of control step ``k`` >= 1, the lag model's at ``lag_s``."""
        alpha, beta = self.weights(lag_s)
        r = np.asarray(residual_m, dtype=float)
        s, c = self._regressors(self._omega, np.array([k], float), alpha, beta)
        s, c = s[:, 0], c[:, 0]
        self._gram += np.stack([s * s, c * c, s * c], axis=-1)
        self._proj += np.stack([s[:, None] * r, c[:, None] * r], axis=1)
        self._rr += r * r
        self._rows.append((int(k), alpha, beta, r))

    @staticmethod
    def _regressors(omega, k, alpha, beta) -> tuple[np.ndarray, np.ndarray]:
        """S, C (frequencies, steps): the response r to v = sin ωk and to v = cos ωk."""
        w, k = np.asarray(omega)[:, None], np.asarray(k, dtype=float)
        s = alpha * np.sin(w * (k - 1)) + beta * np.sin(w * k)
        c = alpha * np.cos(w * (k - 1)) + beta * np.cos(w * k)
        return s, c

    @staticmethod
    def _solve(ss, cc, sc, sr, cr) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(a, b, explained sum of squares) of r ≈ a S + b C from the sums."""
        det = ss * cc - sc**2
        det = np.where(det > 0, det, np.inf)
        a = (cc * sr - sc * cr) / det
        b = (ss * cr - sc * sr) / det
        return a, b, a * sr + b * cr

    @property
    def n_steps(self) -> int:
        return len(self._rows)

    def estimate(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(amplitude [m], frequency [Hz], phase [rad], share of the residual explained), each
        (3,): the best sinusoid of each winch (zeros before any step)."""
        out = np.zeros((4, 3))
        if not self._rows:
            return out[0], out[1], out[2], out[3]
        ss, cc, sc = (g[:, None] for g in self._gram.T)  # (frequency, 1) each
        _, _, explained = self._solve(ss, cc, sc, self._proj[:, 0], self._proj[:, 1])
        best = self.freqs_hz[np.argmax(explained, axis=0)]  # coarse peak per winch
        k = np.array([row[0] for row in self._rows], float)
        alpha = np.array([row[1] for row in self._rows])
        beta = np.array([row[2] for row in self._rows])
        r = np.stack([row[3] for row in self._rows])  # (steps, 3)
        offsets = np.arange(
            -FINE_HALF_WIDTH_HZ, FINE_HALF_WIDTH_HZ + 0.5 * FINE_STEP_HZ, FINE_STEP_HZ
        )
        for i in range(3):
            freqs = best[i] + offsets
            s, c = self._regressors(2 * np.pi * freqs * self.dt_s, k, alpha, beta)
            a, b, ex = self._solve(
                (s * s).sum(1), (c * c).sum(1), (s * c).sum(1), s @ r[:, i], c @ r[:, i]
            )
            j = int(np.argmax(ex))
            share = ex[j] / self._rr[i] if self._rr[i] > 0 else 0.0
            out[:, i] = np.hypot(a[j], b[j]), freqs[j], np.arctan2(b[j], a[j]), share
        return out[0], out[1], out[2], out[3]


class IdentifiedFeedforward:
    """The oracle's feedforward planned every step for the identified draw (module docstring;
    the ``identified_feedforward`` baseline). Bound to the single env it acts on; call
    :meth:`reset` after ``env.reset``. ``vibration=False`` leaves the vibration unidentified
    (the ablation of ``docs/results/baselines.md``).
    """

    def __init__(self, env: Any, name: str = "identified_feedforward", vibration: bool = True):
        self.name, self.env, self.vibration = name, env.unwrapped, bool(vibration)
        self._k: int | None = None

    @classmethod
    def for_env(cls, env: Any) -> IdentifiedFeedforward:
        return cls(env)

    def reset(self) -> None:
        u = self.env
        winch = u.nominal.winch
        self.offsets = MastOffsetEstimator.for_env(u)
        self.lag = LagEstimator(winch, u.dt, u.n_substeps)
        band = vibration_band_hz(u.randomization.vibration_freq_hz, u.dt)
        self.vibration_fit = VibrationEstimator(winch, u.dt, u.n_substeps, band)
        # nothing to fit where the ablation turns it off or the randomisation draws none
        self._fit_vibration = self.vibration and u.randomization.vibration_amplitude_m[1] > 0
        self._vibration = np.zeros((3, 3))  # amplitude, frequency, phase of each winch
        self._k, self._rest, self._command = 0, None, None

    def domain(self) -> EpisodeDomain:
        """The draw as identified so far (what the feedforward is planned for; its sensors are
        the nominal ones, which the planner does not read)."""
        nominal = self.env.nominal
        off, share = self.offsets.offsets[0], self.offsets.stretch_share[0]
        robot = nominal.replace(
            cable=dataclasses.replace(
                nominal.cable, stiffness_ea_n=nominal.cable.stiffness_ea_n / (1 + np.mean(share))
            ),
            winch=dataclasses.replace(nominal.winch, lag_s=self.lag.lag_s),
        )
        amplitude, freq, phase = self._vibration
        return EpisodeDomain(
            robot=robot,
            sensors=SensorParams(),
            mast_angle_offset_rad=off[:3],
            mast_height_offset_m=off[3:],
            vibration_amplitude_m=amplitude,
            vibration_freq_hz=freq,
            vibration_phase_rad=phase,
        )

    def _observe(self, info: dict[str, Any]) -> None:
        """Add the control step ``info`` reports (the reset's at k = 0) to the estimators."""
        u, k = self.env, self._k
        rest = np.asarray(info["winch_length_m"], dtype=float)
        command = u.winch_command(k, np.asarray(info["correction_m"], dtype=float))
        if k > 0:
            lag = self.lag
            lag.update(self._rest, self._command, command, rest)
            if self._fit_vibration and k > 1:  # the reset settles without the vibration v_0
                # the residual of the lag model as it stood before this step
                self.vibration_fit.update(k, rest - lag.prior_prediction_m, lag.prior_lag_s)
            n = self.vibration_fit.n_steps
            if self._fit_vibration and n >= MIN_VIBRATION_STEPS and n % REFIT_EVERY_STEPS == 0:
                amplitude, freq, phase, share = self.vibration_fit.estimate()
                self._vibration = np.stack(
                    [np.where(share >= MIN_EXPLAINED, amplitude, 0.0), freq, phase]
                )
        self._rest, self._command = rest.copy(), command
        self.offsets.update(
            rest[None],
            np.asarray(info["reference_tension_n"], dtype=float)[None],
            np.asarray(info["p_ref_m"], dtype=float)[None],
            np.asarray(info["measured_error_m"], dtype=float)[None],
        )

    def act(self, obs: np.ndarray, info: dict[str, Any]) -> np.ndarray:
        if self._k is None:
            raise RuntimeError("call reset() after env.reset() before act()")
        self._observe(info)
        u = self.env
        self._k = min(self._k + 1, u.episode_steps)  # the step this action is for
        target = oracle_corrections(u, self.domain(), steps=np.array([self._k]))[0]
        step_m = u.max_correction_rate_m_s * u.dt
        now = np.asarray(info["correction_m"], dtype=float)
        return action_for_correction(target, now, step_m).astype(np.float32)
