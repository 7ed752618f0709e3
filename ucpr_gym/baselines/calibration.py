"""Online mast calibration for ``UCPR-v0``: a least-squares estimate of the mast offsets, and
the cascade that uses it (the ``calibrating_cascade`` baseline).

The masts of ``UCPR-v0`` stand where the model does not put them: each has an unknown angle
offset Δθ_i and height offset ΔH_i (the randomisation draws them per episode). Nothing
reports them, but they are in what a deployable controller reads: the winch encoders give
the rest length L0_i of cable i, the motion capture the end-effector position p (delayed by
``sensor_delay_steps``), the plan the tension T_i. A cable's true length is L0_i (1 + T_i/EA)
and is |A_i(Δθ_i, ΔH_i) − B_i(p)|, so the residual of the nominal model

    y_i = L0_i (1 + T_i/EA) − |A_i(0, 0) − B_i(p)|
        ≈ ∂|l_i|/∂Δθ_i · Δθ_i + ∂|l_i|/∂ΔH_i · ΔH_i − c_i · L0_i T_i / EA

is linear in the offsets (the Jacobian of eq. 8, :func:`~ucpr_gym.model.kinematics.jacobian`)
and in c_i, the share by which the true stretch differs from the planned one (payload and
stiffness; T_i is the plan's tension). Cable i depends on mast i only, so each cable is a
3-unknown regression, solved after every control step in information form (recursive least
squares) with a Gaussian prior: mean and standard deviation of the randomisation's uniform
ranges (a builder's calibration tolerance), measurement noise ``noise_m``.

How well the offsets are identified over an episode (heights within the first half-second,
angles only as the end effector moves round the loop and each cable's direction turns) is
measured by ``scripts/ucpr_calibration_probe.py``: ``docs/results/baselines.md``.

:class:`CalibratingCascade` is the cascade with this estimate in its inner loop's model: the
rest lengths it drives the encoders to are those of the pulleys where the estimate puts
them, so the calibration error is removed by the fast encoder loop as soon as it is
identified instead of by the slow, noisy loop on the motion capture.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ucpr_gym.baselines.tracking import CascadeController, single_env_of
from ucpr_gym.envs.randomization import Randomization
from ucpr_gym.laws.cable import stretched_length_m
from ucpr_gym.model.kinematics import make_q, mast_partials
from ucpr_gym.params import RobotParams

__all__ = ["CalibratingCascade", "MastOffsetEstimator", "offset_prior"]

#: Measurement noise of the residual y_i (m), tuned on validation seeds
#: (``docs/results/baselines.md``); the motion capture's default noise is 2e-4 m per axis.
NOISE_M = 3e-4
#: Prior standard deviation of c_i (the stretch share): payload ±20 % and stiffness ±30 %
#: of the default randomisation, to first order.
STRETCH_STD = 0.2
#: Floor of a prior standard deviation (rad or m): a range switched off pins its offset.
_MIN_STD = 1e-7


def _uniform(r: tuple[float, float]) -> tuple[float, float]:
    """Mean and standard deviation of a uniform range."""
    lo, hi = r
    return 0.5 * (lo + hi), max((hi - lo) / np.sqrt(12.0), _MIN_STD)


def offset_prior(randomization: Randomization) -> tuple[np.ndarray, np.ndarray]:
    """Prior mean and standard deviation (6,) of the mast offsets (Δθ1..3 [rad], ΔH1..3 [m])
    from the ranges ``randomization`` draws them from."""
    ma, sa = _uniform(randomization.mast_angle_offset_rad)
    mh, sh = _uniform(randomization.mast_height_offset_m)
    return np.repeat([ma, mh], 3), np.repeat([sa, sh], 3)


class MastOffsetEstimator:
    """Recursive least-squares estimate of the mast offsets of ``num_envs`` robots (module
    docstring).

    Call :meth:`update` once per control step with that step's ``info`` entries (batched,
    (N, 3) each): the encoders' rest lengths and the plan's reference position and tension of
    the step, and the measured tracking error, which is ``delay_steps`` old; the rows are
    aligned to the measurement's time by a buffer of the last ``delay_steps`` + 1 steps,
    filled with the first step's values at a reset as the env fills its sensor buffer.
    """

    def __init__(
        self,
        robot: RobotParams,
        delay_steps: int,
        prior_mean: np.ndarray,
        prior_std: np.ndarray,
        noise_m: float = NOISE_M,
        stretch_std: float = STRETCH_STD,
        num_envs: int = 1,
    ):
        mean, std = np.asarray(prior_mean, dtype=float), np.asarray(prior_std, dtype=float)
        if mean.shape != (6,) or std.shape != (6,) or not np.all(std > 0):
            raise ValueError(
                f"prior_mean and prior_std must have shape (6,) with std > 0, got {mean!r}, {std!r}"
            )
        if isinstance(delay_steps, bool) or not isinstance(delay_steps, (int, np.integer)):
            raise ValueError(f"delay_steps must be an int >= 0, got {delay_steps!r}")
        if delay_steps < 0 or not (noise_m > 0 and stretch_std > 0):
            raise ValueError(
                f"delay_steps must be >= 0 and noise_m, stretch_std > 0, got {delay_steps!r}, "
                f"{noise_m!r}, {stretch_std!r}"
            )
        self.robot, self.delay, self.num_envs = robot, int(delay_steps), int(num_envs)
        self.weight = 1.0 / float(noise_m) ** 2
        # per cable i: unknowns (Δθ_i, ΔH_i, c_i); prior information and its mean's share
        mean3 = np.stack([mean[:3], mean[3:], np.zeros(3)], -1)  # (cable, 3)
        std3 = np.stack([std[:3], std[3:], np.full(3, float(stretch_std))], -1)
        self._prior_info = np.zeros((3, 3, 3))
        idx = np.arange(3)
        self._prior_info[:, idx, idx] = 1.0 / std3**2
        self._prior_eta = mean3 / std3**2
        self.reset()

    @classmethod
    def for_env(cls, env: Any, **kwargs: Any) -> MastOffsetEstimator:
        """An estimator for ``env`` (a ``UCPR-v0`` env or its batched vector env): its
        nominal robot, sensor delay, randomisation ranges and number of rows."""
        base = single_env_of(env)
        mean, std = offset_prior(base.randomization)
        n = int(getattr(env.unwrapped, "num_envs", 1))
        return cls(base.nominal, base.sensor_delay_steps, mean, std, num_envs=n, **kwargs)

    def reset(self, mask: np.ndarray | None = None) -> None:
        """Forget every row's data, or those where ``mask`` (N,) is True."""
        n = self.num_envs
        if mask is None or not hasattr(self, "_info"):
            self._info = np.broadcast_to(self._prior_info, (n, 3, 3, 3)).copy()
            self._eta = np.broadcast_to(self._prior_eta, (n, 3, 3)).copy()
            self._buffer = np.zeros((n, self.delay + 1, 9))  # rest length, tension, p_ref
            self._fresh = np.ones(n, dtype=bool)
            self._solve()
            return
        mask = np.asarray(mask, dtype=bool)
        self._info[mask], self._eta[mask] = self._prior_info, self._prior_eta
        self._fresh |= mask
        self._solve()

    def _solve(self) -> None:
        self._theta = np.linalg.solve(self._info, self._eta[..., None])[..., 0]  # (N, cable, 3)

    @property
    def offsets(self) -> np.ndarray:
        """The current estimate (N, 6): Δθ1..3 [rad], ΔH1..3 [m]."""
        return np.concatenate([self._theta[..., 0], self._theta[..., 1]], axis=-1)

    @property
    def stretch_share(self) -> np.ndarray:
        """The current estimate of c_i (N, 3)."""
        return self._theta[..., 2].copy()

    def update(
        self,
        winch_length_m: np.ndarray,
        reference_tension_n: np.ndarray,
        p_ref_m: np.ndarray,
        measured_error_m: np.ndarray,
    ) -> np.ndarray:
        """Add one control step's data (each (N, 3)); the new estimate (N, 6)."""
        now = np.concatenate(
            [np.asarray(a, dtype=float) for a in (winch_length_m, reference_tension_n, p_ref_m)],
            axis=-1,
        )
        buf = self._buffer
        buf[:, :-1] = buf[:, 1:].copy()  # shift every row by one step, the newest last
        buf[:, -1] = now
        buf[self._fresh] = now[self._fresh, None, :]  # a restarted row: its first step only
        self._fresh[:] = False
        old = self._buffer[:, 0]  # the step the measurement is of
        rest, tension, p_ref = old[:, 0:3], old[:, 3:6], old[:, 6:9]
        p = p_ref + np.asarray(measured_error_m, dtype=float)
        q = make_q(p)
        length, d_theta, d_height = mast_partials(self.robot, q)  # each (N, cable)
        ea = self.robot.cable.stiffness_ea_n
        x = np.stack([d_theta, d_height, -rest * tension / ea], axis=-1)  # (N, cable, 3)
        y = stretched_length_m(rest, tension, ea) - length  # (N, cable)
        self._info += self.weight * x[..., :, None] * x[..., None, :]
        self._eta += self.weight * x * y[..., None]
        self._solve()
        return self.offsets


class CalibratingCascade(CascadeController):
    """The cascade with the online calibration in its inner loop's model (module docstring;
    the ``calibrating_cascade`` baseline).

    Each step it adds the step's data to a :class:`MastOffsetEstimator` and computes the
    inner loop's target rest lengths with the pulleys at the estimated offsets. Uses only
    what the cascade uses (the nominal model, the plan, the encoders and the motion capture)
    plus the randomisation's ranges as its prior. Gains: k_i = 0.3 /s, k_w = 20 /s (the
    cascade's). The outer integral starts cold (:attr:`starts_warm` False): the inner loop
    removes the start's calibration offset, and a warm start would add it twice; the small
    integrator is kept for what the model does not cover. How the gains were tuned and what
    it scores: ``docs/results/baselines.md``.

    ``estimator``: the :class:`MastOffsetEstimator` it feeds (one row per env); built
    directly without one, it assumes UCPR-v0's defaults (a sensor delay of 1 step, the
    default randomisation's ranges as the prior), while :meth:`for_env` reads both from the
    env.
    """

    starts_warm = False

    def __init__(
        self,
        robot: RobotParams,
        dt_s: float,
        max_correction_m: float,
        max_rate_m_s: float,
        estimator: MastOffsetEstimator | None = None,
        name: str = "calibrating_cascade",
        **gains: Any,
    ):
        defaults = {"ki": 0.3}
        num_envs = int(gains.get("num_envs", 1))
        if estimator is None:
            mean, std = offset_prior(Randomization())
            estimator = MastOffsetEstimator(robot, 1, mean, std, num_envs=num_envs)
        if estimator.num_envs != num_envs:
            raise ValueError(
                f"the estimator has {estimator.num_envs} rows, the controller {num_envs}"
            )
        self.estimator = estimator
        super().__init__(
            robot, dt_s, max_correction_m, max_rate_m_s, name=name, **(defaults | gains)
        )

    @classmethod
    def for_env(cls, env: Any, **gains: Any) -> CalibratingCascade:
        """A controller for ``env`` whose estimator has the env's sensor delay and prior."""
        if gains.get("estimator") is None:
            gains["estimator"] = MastOffsetEstimator.for_env(env)
        return super().for_env(env, **gains)

    def reset(self, mask: np.ndarray | None = None) -> None:
        super().reset(mask)
        if hasattr(self, "estimator"):
            self.estimator.reset(mask)

    def _model_offsets(self, info: dict[str, Any]) -> np.ndarray | None:
        return self.estimator.update(
            info["winch_length_m"],
            info["reference_tension_n"],
            info["p_ref_m"],
            info["measured_error_m"],
        )
