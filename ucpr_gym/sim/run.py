"""Run a feedforward plan through the simulator and record what happened (used by the CLI)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ucpr_gym.control.feedforward import FeedforwardExecutor
from ucpr_gym.sim.simulator import UcprSim

__all__ = ["Trace", "run_feedforward"]


@dataclass(frozen=True)
class Trace:
    """Samples every ``sample_dt_s`` of a simulated run (N samples).

    Attributes:
        t_s: (N,) times.
        p_m, p_ref_m: (N, 3) true end-effector position and the reference.
        cable_length_m: (N, 3) actual (stretched) cable lengths.
        tension_n: (N, 3) simulated tensions (physics, no sensor noise).
        tension_model_n: (N, 3) inverse-dynamics tensions of the reference.
        mast_torque_n_m, mast_force_n: (N, 3) mast efforts PyBullet applied.
        slack_periods, overload_periods: (3,) number of recording periods in which the cable
            was slack / overloaded in some substep.
        frames: rendered images (only if requested).
    """

    t_s: np.ndarray
    p_m: np.ndarray
    p_ref_m: np.ndarray
    cable_length_m: np.ndarray
    tension_n: np.ndarray
    tension_model_n: np.ndarray
    mast_torque_n_m: np.ndarray
    mast_force_n: np.ndarray
    slack_periods: np.ndarray
    overload_periods: np.ndarray
    frames: tuple[np.ndarray, ...] = ()


def run_feedforward(
    sim: UcprSim, executor: FeedforwardExecutor, sample_dt_s: float, frame_dt_s: float | None = None
) -> Trace:
    """Reset ``sim`` at the reference start and feed it the feedforward at the physics rate.

    Args:
        sim: the simulator (its robot may differ from the executor's nominal one).
        executor: the feedforward controller.
        sample_dt_s: recording period; a multiple of the physics step.
        frame_dt_s: if given, also render a frame every this many seconds (a multiple of
            ``sample_dt_s``; needs ``render_mode="rgb_array"``).
    """
    n_sub = sim.params.substeps(sample_dt_s)
    dt = sim.params.physics_dt_s
    n_samples = int(np.floor(executor.duration_s / sample_dt_s + 1e-9)) + 1
    frame_every = None
    if frame_dt_s is not None:
        frame_every = max(1, round(frame_dt_s / sample_dt_s))
    n_phys = (n_samples - 1) * n_sub
    t_phys = np.minimum(np.arange(n_phys + 1) * dt, executor.duration_s)
    plan = executor.plan(t_phys)
    sim.reset(p_m=plan.p_m[0], mast_angle_rad=plan.mast_angle_rad, mast_height_m=plan.mast_height_m)
    keys = ("p_m", "cable_length_m", "tension_n", "mast_torque_n_m", "mast_force_n")
    rec = {k: np.empty((n_samples, 3)) for k in keys}
    slack = np.zeros(3, dtype=int)
    overload = np.zeros(3, dtype=int)
    frames = []
    for k in range(n_samples):
        st = sim.state()
        for key in keys:
            rec[key][k] = getattr(st, key)
        if frame_every is not None and k % frame_every == 0:
            frames.append(sim.render())
        if k + 1 < n_samples:
            ev = sim.step_sequence(plan.command_m[k * n_sub : (k + 1) * n_sub])
            slack += ev.slack
            overload += ev.overload
    idx = np.arange(n_samples) * n_sub
    return Trace(
        t_s=t_phys[idx],
        p_m=rec["p_m"],
        p_ref_m=plan.p_m[idx],
        cable_length_m=rec["cable_length_m"],
        tension_n=rec["tension_n"],
        tension_model_n=plan.tension_n[idx],
        mast_torque_n_m=rec["mast_torque_n_m"],
        mast_force_n=rec["mast_force_n"],
        slack_periods=slack,
        overload_periods=overload,
        frames=tuple(frames),
    )
