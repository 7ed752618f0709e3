"""The receding-horizon mast planner and the rollout that verifies a plan on the model.

Pure numpy (no pybullet), so that the scenario generator, the scripted baseline and the tests
share one planner. Conventions (:mod:`ucpr_gym.masts.mast_model`): a mast configuration is
``m = [Δθ1..3, ΔH1..3]`` (rad, m), offsets from nominal in the *model's* coordinates; the
cable clearances are :func:`~ucpr_gym.masts.clearance.segment_clearance`'s.

:class:`MastPlanner` decides a target configuration every ``replan_s``: cable i depends only on
mast i, so per mast it scores a grid of (Δθ_i, ΔH_i) targets by the minimum clearance of cable i
over the upcoming ``window_s`` of the reference *while the mast travels there* (rate- and
acceleration-limited ramps from the current state, so a move that sweeps the cable through an
obstacle scores 0), then combines the best candidates of the three masts into the
configuration with the largest capped minimum clearance whose tensions stay ≥ T_min +
``tension_margin_n`` along the window (statics plus the reference's acceleration, 3x3 solve).
:func:`plan_rollout` runs a planner (this one or
:class:`~ucpr_gym.masts.route.MastRoutePlanner`) from the nominal state with the simulator's
set-point law; :func:`rollout_margins` scores what it returns.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Sequence

import numpy as np

from ucpr_gym.geometry import Obstacle
from ucpr_gym.laws.setpoints import setpoint_step
from ucpr_gym.masts import route_kernel
from ucpr_gym.masts.clearance import segment_clearance
from ucpr_gym.masts.mast_model import MastPlannerBase, mast_ramp, mast_tensions, pulleys
from ucpr_gym.model.kinematics import attachment_offsets
from ucpr_gym.params import RobotParams
from ucpr_gym.settings import ActuatorParams

__all__ = ["MastPlanner", "plan_rollout", "rollout_margins"]

_PLANNER_ITERS = 16  # 0.618^16 = 5e-4 of a 0.6 m cable: < 0.3 mm of distance


class MastPlanner(MastPlannerBase):
    """Receding-horizon search for mast targets (see the module docstring).

    Args:
        robot: the nominal model.
        obstacles: the scene.
        reference_p_m, reference_a_m_s2: (N, 3) reference sampled every ``dt_s`` from t = 0.
        dt_s: sample period of the reference.
        window_s, window_samples: look-ahead and its samples.
        angle_steps, height_steps: grid of candidate targets per mast over the travel.
        clearance_cap_m: clearance beyond which more is not better (then less motion wins).
        travel_weight: cost per unit of normalised target change (in metres of clearance).
        nominal_weight: cost per unit of normalised offset from nominal, so that a mast goes
            back once the obstacle is passed (the nominal state has the most tension margin).
        tension_margin_n: required tension above T_min along the window.
        top_k: candidates per mast combined when the best combination is tension-infeasible.
        actuators: the simulator's actuator settings (set-point accelerations; default
            ``ActuatorParams()``).
    """

    def __init__(
        self,
        robot: RobotParams,
        obstacles: Sequence[Obstacle],
        reference_p_m: np.ndarray,
        reference_a_m_s2: np.ndarray,
        dt_s: float,
        window_s: float = 3.0,
        window_samples: int = 16,
        angle_steps: int = 9,
        height_steps: int = 3,
        clearance_cap_m: float = 0.06,
        travel_weight: float = 0.01,
        tension_margin_n: float = 2.0,
        top_k: int = 8,
        nominal_weight: float = 0.02,
        actuators: ActuatorParams | None = None,
    ):
        super().__init__(
            robot,
            obstacles,
            reference_p_m,
            reference_a_m_s2,
            dt_s,
            tension_margin_n,
            top_k,
            actuators,
        )
        lim = self.limits
        ang = np.linspace(lim.low[0], lim.high[0], angle_steps)
        hgt = np.linspace(lim.low[3], lim.high[3], height_steps)
        self.grid = np.array(list(itertools.product(ang, hgt)))  # (K, 2): Δθ_i, ΔH_i
        self.tau = np.linspace(window_s / window_samples, window_s, window_samples)
        self.cap, self.travel_weight = clearance_cap_m, travel_weight
        self.nominal_weight = nominal_weight
        self._scale = np.array([lim.high[0]] * 3 + [lim.high[3]] * 3)
        self._nominal = int(np.argmin(np.abs(self.grid).sum(-1)))
        self._target: np.ndarray | None = None

    def reset(self) -> None:
        """Forget the last target (a new episode)."""
        self._target = None

    def _window(self, k0: int) -> np.ndarray:
        return np.minimum(k0 + np.round(self.tau / self.dt).astype(int), len(self.p) - 1)

    def decide(self, k: int, masts_now: np.ndarray) -> np.ndarray:
        """The target configuration (6,) at reference sample ``k`` from ``masts_now`` (6,).

        The last target is kept while it gives every cable ``clearance_cap_m`` over the
        window with feasible tension (one cheap check); otherwise the grid search runs.
        """
        now = np.asarray(masts_now, dtype=float)
        if not self.obstacles:
            return np.zeros(6)
        idx = self._window(k)
        p = self.p[idx]  # (k, 3)
        lim, grid = self.limits, self.grid
        if self._target is not None and not np.any(self._target):
            # fast path: nominal is still good enough (away from nominal, search again so the
            # masts return once the obstacle is passed)
            hold = mast_ramp(now, self._target, self.tau, lim.rate, lim.accel)  # (k, 6)
            b = p[:, None, :] + self.offsets
            clear = segment_clearance(
                b, pulleys(self.robot, hold), self.obstacles, _PLANNER_ITERS
            ).min()
            if clear >= self.cap and self._tension_ok(p, self.acc[idx], hold[None])[0]:
                return self._target.copy()
        scores, trajs, cands = [], [], []
        for i in range(3):
            start = now[[i, 3 + i]]
            cand = np.vstack([grid, start])  # the grid and holding still
            traj = mast_ramp(
                start, cand, self.tau, lim.rate[[i, 3 + i]], lim.accel[[i, 3 + i]]
            )  # (K, k, 2)
            th = self.robot.mast_angles_rad[i] + traj[..., 0]
            a = np.stack(
                [
                    self.robot.base_radius_m * np.cos(th),
                    self.robot.base_radius_m * np.sin(th),
                    self.robot.mast_heights_m[i] + traj[..., 1],
                ],
                axis=-1,
            )
            b = p + self.offsets[i]
            clear = segment_clearance(b, a, self.obstacles, _PLANNER_ITERS).min(axis=(-1, -2))
            move = np.abs(cand - start) / self._scale[[i, 3 + i]]
            offset = np.abs(cand) / self._scale[[i, 3 + i]]
            scores.append(
                np.minimum(clear, self.cap)
                - self.travel_weight * move.sum(-1)
                - self.nominal_weight * offset.sum(-1)
            )
            trajs.append(traj)
            cands.append(cand)
        # Couple the masts through the tensions: every combination of each mast's top_k
        # candidates (plus holding still and nominal), scored by the worst of the three.
        keep = [
            np.unique(np.concatenate([np.argsort(-sc)[: self.top_k], [len(sc) - 1, self._nominal]]))
            for sc in scores
        ]
        ii, jj, kk = (g.ravel() for g in np.meshgrid(*keep, indexing="ij"))
        s3 = np.stack([scores[0][ii], scores[1][jj], scores[2][kk]])
        combo_score = s3.min(axis=0) + 0.1 * s3.sum(axis=0)  # worst first, then the others
        sel = (trajs[0][ii], trajs[1][jj], trajs[2][kk])  # (C, k, 2) each
        paths = np.concatenate(
            [np.stack([t[..., 0] for t in sel], -1), np.stack([t[..., 1] for t in sel], -1)], -1
        )  # (C, k, 6)
        ok = self._tension_ok(p, self.acc[idx], paths)
        if not np.any(ok):
            self._target = None
            return np.zeros(6)  # nothing feasible: nominal, where the reference is feasible
        c = int(np.argmax(np.where(ok, combo_score, -np.inf)))
        best = [cands[0][ii[c]], cands[1][jj[c]], cands[2][kk[c]]]
        self._target = np.array(
            [best[0][0], best[1][0], best[2][0], best[0][1], best[1][1], best[2][1]]
        )
        return self._target.copy()

    def _tension_ok(self, p: np.ndarray, acc: np.ndarray, masts: np.ndarray) -> np.ndarray:
        """Per leading index of ``masts`` (..., k, 6): tensions within [T_min + margin, T_max]
        at every window sample."""
        tension = mast_tensions(self.robot, p, acc, masts)
        return np.all(
            (tension >= self.t_min) & (tension <= self.robot.cable.tension_max_n), axis=(-1, -2)
        )


def plan_rollout(
    planner: MastPlanner,
    replan_steps: int,
    substeps: int = 2,
    check: Callable[[int, int, np.ndarray], bool] | None = None,
    check_steps: int = 100,
) -> np.ndarray | None:
    """Mast configurations (N, 6) at every reference sample when ``planner`` runs from the
    nominal state, deciding every ``replan_steps`` samples (set-points integrated at
    ``dt/substeps``): the model-side verification the scenario generator uses.

    ``check(lo, hi, masts[lo:hi])``, if given, is called after every ``check_steps`` samples;
    when it returns False the rollout stops and returns None (what has been rolled out is the
    same as without a check)."""
    n = len(planner.p)
    pos, vel, target = np.zeros(6), np.zeros(6), np.zeros(6)
    planner.reset()
    out = np.zeros((n, 6))
    h = planner.dt / substeps
    lim = planner.limits
    k = 1
    while k < n:
        if (k - 1) % replan_steps == 0:
            target = planner.decide(k - 1, pos)
        end = min(n, k + replan_steps - (k - 1) % replan_steps)  # samples of this target
        if route_kernel.AVAILABLE:  # the set-point law compiled (the same results)
            out[k:end], pos, vel = route_kernel.setpoint_run(
                pos, vel, target, lim.rate, lim.accel, h, substeps, end - k
            )
        else:
            for j in range(k, end):
                if not (np.array_equal(pos, target) and not vel.any()):  # at rest: stays
                    for _ in range(substeps):
                        pos, vel = setpoint_step(pos, vel, target, lim.rate, lim.accel, h)
                out[j] = pos
        for j in range(k, end):
            if check is not None and (j + 1) % check_steps == 0:
                if not check(j + 1 - check_steps, j + 1, out[j + 1 - check_steps : j + 1]):
                    return None
        k = end
    return out


def rollout_margins(
    robot: RobotParams,
    obstacles: Sequence[Obstacle],
    p_m: np.ndarray,
    a_m_s2: np.ndarray,
    masts: np.ndarray,
    cap_m: float | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Per sample: min cable clearance (N,) and min raw tension (N,) for configurations (N, 6)
    (clearances capped at ``cap_m`` if given, as :func:`segment_clearance`)."""
    a = pulleys(robot, masts)  # (N, 3, 3)
    b = p_m[:, None, :] + attachment_offsets(robot)
    clear = (
        segment_clearance(b, a, obstacles, cap_m=cap_m).min(axis=(-1, -2))
        if obstacles
        else np.full(len(p_m), np.inf)
    )
    return clear, mast_tensions(robot, p_m, a_m_s2, masts).min(axis=-1)
