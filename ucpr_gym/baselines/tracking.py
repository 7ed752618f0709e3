"""Scripted baselines for ``UCPR-v0``: zero correction, an integrator and the encoder cascade.

Every controller acts on a batch of robots: its state has a leading axis of ``num_envs`` rows,
:meth:`act_batch` maps a batched ``info`` (arrays (N, ...), as a Gymnasium ``VectorEnv`` gives
it) to actions (N, 3) and ``reset(mask)`` restarts some rows (autoreset). The single-env
interface of :mod:`ucpr_gym.evaluation.loop` (``reset()``, ``act(obs, info)``) is the batch of one,
so one law serves ``gymnasium.make`` and the batched backend.
"""

from __future__ import annotations

import warnings
from typing import Any

import gymnasium as gym
import numpy as np

from ucpr_gym.envs.tracking.task import action_for_correction
from ucpr_gym.errors import UcprDeprecationWarning
from ucpr_gym.laws.cable import prestretched_rest_length_m
from ucpr_gym.model.kinematics import cable_vectors, make_q
from ucpr_gym.params import RobotParams

__all__ = [
    "CascadeController",
    "FeedbackController",
    "ZeroCorrection",
    "single_env_of",
]


def single_env_of(env: Any) -> Any:
    """The unwrapped single env of ``env``: itself, the template of a batched ``UCPR-v0``
    vector env (which holds its settings and nominal model) or a ``SyncVectorEnv``'s first."""
    base = env.unwrapped
    if hasattr(base, "template"):
        return base.template
    if hasattr(base, "envs"):
        return base.envs[0].unwrapped
    return base


def _batched(info: dict[str, Any], keys: tuple[str, ...]) -> dict[str, np.ndarray]:
    """One env's ``info`` entries ``keys`` as a batch of one (1, ...)."""
    return {k: np.asarray(info[k], dtype=float)[None] for k in keys if k in info}


class ZeroCorrection:
    """The planner's feedforward alone (action 0): what planning without feedback achieves."""

    def __init__(self, name: str = "zero", num_envs: int = 1):
        self.name, self.num_envs = name, int(num_envs)

    def reset(self, mask: np.ndarray | None = None) -> None:
        """Stateless."""

    def act_batch(self, obs: Any, info: dict[str, Any]) -> np.ndarray:
        return np.zeros((self.num_envs, 3), dtype=np.float32)

    def act(self, obs: np.ndarray, info: dict[str, Any]) -> np.ndarray:
        return np.zeros(3, dtype=np.float32)


class FeedbackController:
    """PID on the measured Cartesian tracking error, on top of the feedforward (the
    ``integral`` baseline with its default gains; ``pid`` is a deprecated alias of that name).

    ``δp = −(k_p e + k_i ∫e dt + k_d ė)`` with e = ``info["measured_error_m"]`` (the motion
    capture error, noisy and delayed like the observation). The env's action is the rate of
    its correction, so the controller sends the action that moves δ_now =
    ``info["correction_m"]`` to δp, ``clip((δp − δ_now) / (rate_max · dt), ±1)``
    (:func:`ucpr_gym.envs.tracking.task.action_for_correction`, the env's own inverse
    scaling). The integral is clamped to the correction range (anti-windup). With
    ``warm_start`` the integral starts at ``e₀ / k_i`` from the first measured error (the
    settled start's sag and calibration offset are corrected at once instead of integrated
    from zero). Works with ``action_mode="cartesian"``.

    Default gains: k_p = 0, k_i = 3 /s, k_d = 0, no warm start (a pure integrator; how they
    were tuned and what they score: ``docs/results/baselines.md``).
    """

    #: The ``info`` entries the controller reads.
    info_keys: tuple[str, ...] = ("measured_error_m", "correction_m")

    def __init__(
        self,
        dt_s: float,
        max_correction_m: float,
        max_rate_m_s: float,
        kp: float = 0.0,
        ki: float = 3.0,
        kd: float = 0.0,
        warm_start: bool = False,
        name: str = "integral",
        num_envs: int = 1,
    ):
        if not (dt_s > 0 and max_correction_m > 0 and max_rate_m_s > 0):
            raise ValueError(
                f"dt_s, max_correction_m and max_rate_m_s must be > 0, got {dt_s}, "
                f"{max_correction_m}, {max_rate_m_s}"
            )
        if isinstance(num_envs, bool) or not isinstance(num_envs, (int, np.integer)):
            raise ValueError(f"num_envs must be an int >= 1, got {num_envs!r}")
        if num_envs < 1:
            raise ValueError(f"num_envs must be an int >= 1, got {num_envs!r}")
        self.name, self.num_envs = name, int(num_envs)
        self.dt_s, self.max_correction_m = float(dt_s), float(max_correction_m)
        self.max_step_m = float(max_rate_m_s) * self.dt_s
        self.kp, self.ki, self.kd = float(kp), float(ki), float(kd)
        self.warm_start = bool(warm_start)
        self.env: gym.Env | None = None
        self.reset()

    @classmethod
    def for_env(cls, env: Any, **gains: Any) -> FeedbackController:
        """A controller with the control period and action scale of ``env``: a ``UCPR-v0``
        env (one row) or its batched vector env (``num_envs`` rows)."""
        base = single_env_of(env)
        if getattr(base, "action_mode", "cartesian") != "cartesian":
            raise ValueError(
                f"{cls.__name__} needs action_mode='cartesian', got {base.action_mode!r}"
            )
        n = int(getattr(env.unwrapped, "num_envs", 1))
        ctrl = cls(
            *cls._model_args(base),
            base.dt,
            base.max_correction_m,
            base.max_correction_rate_m_s,
            num_envs=n,
            **gains,
        )
        ctrl.env = base
        return ctrl

    @staticmethod
    def _model_args(base: gym.Env) -> tuple:
        """Leading constructor arguments taken from the env (none: the pid is model-free)."""
        return ()

    def reset(self, mask: np.ndarray | None = None) -> None:
        """Restart every row, or those where ``mask`` (N,) is True."""
        n = self.num_envs
        if mask is None or not hasattr(self, "_integral"):
            self._integral, self._prev = np.zeros((n, 3)), np.zeros((n, 3))
            self._fresh = np.ones(n, dtype=bool)
            return
        mask = np.asarray(mask, dtype=bool)
        self._integral[mask] = self._prev[mask] = 0.0
        self._fresh |= mask

    def _pid_targets(
        self, info: dict[str, Any], transient_m: np.ndarray | float = 0.0
    ) -> np.ndarray:
        """Update the PID state with this step's measured errors (N, 3); the corrections δp.

        ``transient_m``: the part of a first error that the motion will remove by itself
        (left out of the warm start)."""
        e = np.asarray(info["measured_error_m"], dtype=float)
        limit = self.max_correction_m / self.ki if self.ki > 0 else np.inf
        fresh = self._fresh[:, None]
        start = (e - transient_m) / self.ki if (self.warm_start and self.ki > 0) else 0.0
        integral = np.where(fresh, start, self._integral)
        self._integral = np.clip(integral + e * self.dt_s, -limit, limit)
        de = np.where(fresh, 0.0, (e - self._prev) / self.dt_s)
        self._prev = e
        self._fresh = np.zeros(self.num_envs, dtype=bool)
        return -(self.kp * e + self.ki * self._integral + self.kd * de)

    def _pid_target(self, info: dict[str, Any]) -> np.ndarray:
        """:meth:`_pid_targets` for one env (3,)."""
        return self._pid_targets(_batched(info, self.info_keys))[0]

    def _actions_towards(self, target_m: np.ndarray, info: dict[str, Any]) -> np.ndarray:
        """The env's actions (N, 3) that move its corrections from ``info["correction_m"]``
        to ``target_m`` (clipped to ±1 by the rate limit)."""
        now = np.asarray(info.get("correction_m", np.zeros_like(target_m)), dtype=float)
        return action_for_correction(target_m, now, self.max_step_m).astype(np.float32)

    def act_batch(self, obs: Any, info: dict[str, Any]) -> np.ndarray:
        """Actions (N, 3) for a batched ``info`` (arrays with a leading N axis)."""
        return self._actions_towards(self._pid_targets(info), info)

    def act(self, obs: np.ndarray, info: dict[str, Any]) -> np.ndarray:
        """The action (3,) of a one-row controller for one env's ``info``."""
        if self.num_envs != 1:
            raise ValueError(f"act() is for one env; this controller has {self.num_envs} rows")
        return self.act_batch(obs, _batched(info, self.info_keys))[0]


class CascadeController(FeedbackController):
    """The integral controller plus an inner loop on the winch encoders (the ``cascade``).

    The feedforward's lag compensation ``τ·dL0/dt`` uses the nominal winch lag; a real lag
    ``τ'`` leaves a rest-length error ``≈ (τ − τ')·dL0/dt`` that follows the reference
    velocity, which an integrator on the (delayed, noisy) position error cannot follow. The
    encoders see it directly and without delay:
    ``e_L = L_enc − L_target(δ − δ_w)``, the encoder reading minus the rest lengths the nominal
    model asks for the outer loop's share of the current correction δ (:meth:`winch_targets`,
    from ``info``'s reference position and tension). The inner loop integrates it into an
    extra Cartesian correction ``δ_w ← δ_w + k_w · dt · U⁻¹ e_L`` (U: unit cable vectors, so a
    too-long cable is shortened), clamped to the correction range; the env is sent the rate
    towards ``δ_pid + δ_w``. Uses the nominal model and the plan only, like the feedforward.

    Gains: k_i = 2 /s, k_w = 20 /s, k_p = k_d = 0. The outer integral starts warm (when
    :attr:`starts_warm`, True here): from the first measured error, which removes the settled
    start's offset at once, less the offset −U⁻¹·e_L that a reference starting with a velocity
    ("unplanned") gets from the lag term of its start command and loses once it moves
    (e_L = 0 for a reference starting at rest). A subclass whose model removes the start's
    offset itself sets :attr:`starts_warm` False. Passing ``warm_start=False`` to a class that
    starts warm is deprecated (``DeprecationWarning``). How the gains were tuned and what they
    score: ``docs/results/baselines.md``.
    """

    #: Whether the outer integral starts from the first measured error by default.
    starts_warm: bool = True

    info_keys = (*FeedbackController.info_keys, "p_ref_m", "reference_tension_n", "winch_length_m")

    def __init__(
        self,
        robot: RobotParams,
        dt_s: float,
        max_correction_m: float,
        max_rate_m_s: float,
        kw: float = 20.0,
        name: str = "cascade",
        **gains: Any,
    ):
        if not kw >= 0:
            raise ValueError(f"kw must be >= 0, got {kw}")
        self.robot, self.kw = robot, float(kw)
        if self.starts_warm and "warm_start" in gains and not gains["warm_start"]:
            warnings.warn(
                f"{type(self).__name__}(warm_start=False), the cascade without its warm start, "
                "is deprecated and will be removed; the cascade starts warm",
                UcprDeprecationWarning,
                stacklevel=2,
            )
        defaults = {"ki": 2.0, "warm_start": self.starts_warm}
        super().__init__(dt_s, max_correction_m, max_rate_m_s, name=name, **(defaults | gains))

    @staticmethod
    def _model_args(base: gym.Env) -> tuple:
        """The nominal robot of the env (the only model the controller uses)."""
        return (base.nominal,)

    def reset(self, mask: np.ndarray | None = None) -> None:
        had_rows = hasattr(self, "_winch")
        super().reset(mask)
        if mask is None or not had_rows:
            self._winch = np.zeros((self.num_envs, 3))
        else:
            self._winch[np.asarray(mask, dtype=bool)] = 0.0

    def winch_targets(
        self,
        p_m: np.ndarray,
        tension_n: np.ndarray,
        mast_offsets: np.ndarray | None = None,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Nominal rest lengths ``|A_i − p| / (1 + T_i/EA)`` (..., 3) for commanded positions
        (..., 3) and the unit cable vectors (..., 3, 3) there: masts nominal, as the model of
        UCPR-v0 has them, or at ``mast_offsets`` (..., 6: Δθ1..3, ΔH1..3) from nominal."""
        off = None if mast_offsets is None else np.asarray(mast_offsets, dtype=float)
        p = np.asarray(p_m, dtype=float)
        q = make_q(p) if off is None else make_q(p, off[..., :3], off[..., 3:])
        vec = cable_vectors(self.robot, q)
        length = np.linalg.norm(vec, axis=-1)
        rest = prestretched_rest_length_m(length, tension_n, self.robot.cable.stiffness_ea_n)
        return rest, vec / length[..., None]

    def _model_offsets(self, info: dict[str, Any]) -> np.ndarray | None:
        """The mast offsets (N, 6) the inner loop's model puts the pulleys at, after this
        step's ``info`` (None: nominal; :class:`~ucpr_gym.baselines.calibration.
        CalibratingCascade` estimates them)."""
        return None

    def act_batch(self, obs: Any, info: dict[str, Any]) -> np.ndarray:
        p_ref = np.asarray(info["p_ref_m"], dtype=float)
        now = np.asarray(info.get("correction_m", np.zeros_like(p_ref)), dtype=float)
        target_m, directions = self.winch_targets(
            p_ref + now - self._winch,
            np.asarray(info["reference_tension_n"], dtype=float),
            self._model_offsets(info),
        )
        err_l = np.asarray(info["winch_length_m"], dtype=float) - target_m
        step = np.linalg.solve(directions, err_l[..., None])[..., 0]
        # A reference that starts moving starts from rest on the command L0 + τ·dL0/dt, not
        # L0: the encoders see that excess, the robot hangs off by −U⁻¹·e_L until it moves.
        outer = self._pid_targets(info, transient_m=-step)
        self._winch = np.clip(
            self._winch + self.kw * self.dt_s * step, -self.max_correction_m, self.max_correction_m
        )
        return self._actions_towards(outer + self._winch, info)
