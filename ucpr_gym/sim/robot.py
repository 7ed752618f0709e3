"""The simulated UCPR: masts on joints, elastic unilateral cables, winches, sensors, obstacles.

Typical use (e.g. a Gymnasium env at 50 Hz over a 1 kHz physics step)::

    sim = UcprSim(robot)                       # any RobotParams (randomised ones too)
    sim.reset(p_m=(0, 0, 0.3))                 # static equilibrium for *these* parameters
    n = sim.params.substeps(0.02)
    events = sim.step(length_cmd_m, mast_angle_rad, mast_height_m, n_substeps=n)
    state = sim.state()                        # true state, tensions, mast efforts
    reading = sim.read_sensors(rng)            # noisy, from the caller's Generator
    clear = sim.clearance()                    # cable-obstacle distances and hits

Per physics substep: one ``getJointStates`` (P, Ṗ and the mast joints), the cable law in plain
floats, one ``setJointMotorControlArray`` (TORQUE_CONTROL) carrying the summed cable force on
the end-effector joints and the equal and opposite pulley forces as mast joint efforts
(``τ_θ = (A × F)_z`` about the base axis, ``f_H = F_z``; the radial part is taken by the rail),
then ``stepSimulation``. The masts are held by PyBullet position motors (force-limited, set-points
rate/acceleration-limited in Python); their reported efforts are PyBullet's applied motor
efforts.

Cable law: ``T = max(0, EA/L0·(L − L0) + c·dL/dt)`` while taut (L > L0), ``T = 0`` while slack
(L ≤ L0): a slack rope does not pull even while its damper term would.
"""

from __future__ import annotations

import math

import numpy as np

from ucpr_gym.control.mast_limits import MastLimits
from ucpr_gym.geometry import Obstacle, segment_distances
from ucpr_gym.model.dynamics import solve_tensions
from ucpr_gym.model.kinematics import attachment_offsets, make_q
from ucpr_gym.params import RobotParams, default_robot
from ucpr_gym.settings import RenderParams, SensorParams, SimParams
from ucpr_gym.sim._pybullet import pybullet
from ucpr_gym.sim.actuators import SetpointBank, WinchBank
from ucpr_gym.sim.bullet import BulletWorld
from ucpr_gym.sim.kernel import run_substeps
from ucpr_gym.sim.scene import (
    EE_JOINTS,
    MAST_ANGLE_JOINTS,
    MAST_HEIGHT_JOINTS,
    NJ,
    build_robot,
    set_masses,
)
from ucpr_gym.sim.sensors import SensorReading, read_sensors
from ucpr_gym.sim.state import (
    Clearance,
    SimSnapshot,
    SimState,
    StepEvents,
    check_lengths,
    check_vector3,
)

__all__ = ["DEFAULT_POSITION_M", "Clearance", "SimSnapshot", "SimState", "StepEvents", "UcprSim"]

DEFAULT_POSITION_M = (0.0, 0.0, 0.3)
RENDER_MODES = ("human", "rgb_array")
_MAST_ORDER = (*MAST_ANGLE_JOINTS, *MAST_HEIGHT_JOINTS)  # set-point order: θ1..3, H1..3


class UcprSim:
    """The UCPR in its own PyBullet world.

    Args:
        robot: parameters of the simulated robot (default: the paper's); may differ from the
            nominal ones a controller uses.
        params: physics step and actuator settings.
        sensors: sensor noise (``SensorParams.ideal()`` for none).
        obstacles: obstacles in the scene.
        render_mode: None, "rgb_array" (TinyRenderer, headless) or "human" (PyBullet GUI).
        render: camera and image settings.
    """

    def __init__(
        self,
        robot: RobotParams | None = None,
        params: SimParams | None = None,
        sensors: SensorParams | None = None,
        obstacles: tuple[Obstacle, ...] = (),
        render_mode: str | None = None,
        render: RenderParams | None = None,
    ):
        if render_mode is not None and render_mode not in RENDER_MODES:
            raise ValueError(
                f"render_mode must be None or one of {RENDER_MODES}, got {render_mode!r}"
            )
        self.robot = default_robot() if robot is None else robot
        self.params = SimParams() if params is None else params
        self.sensors = SensorParams() if sensors is None else sensors
        self.render_mode = render_mode
        self._world = BulletWorld(
            self.params.physics_dt_s,
            self.robot.gravity_m_s2,
            gui=render_mode == "human",
            solver_iterations=self.params.solver_iterations,
        )
        c = self._world.client
        self._body = build_robot(c, self.robot)
        self._bind(c)
        self._obstacles: tuple[Obstacle, ...] = ()
        self._obstacle_bodies: list[int] = []
        self._snapshots: set[int] = set()
        self._renderer = None
        self._step_count = 0
        self._configure(self.robot)
        self.set_obstacles(obstacles)
        if render_mode is not None:
            from ucpr_gym.sim.render import Renderer

            self._renderer = Renderer(c, self.robot, render or RenderParams(), render_mode)
        self.reset()

    # --- set-up ------------------------------------------------------------------------------

    def _bind(self, c) -> None:
        cid = c._client
        body = self._body
        joints = list(range(NJ))
        self._get_states = lambda: pybullet.getJointStates(body, joints, physicsClientId=cid)
        self._fn_set = pybullet.setJointMotorControlArray
        self._fn_step = pybullet.stepSimulation
        self._cid = cid

    def _configure(self, robot: RobotParams) -> None:
        """Cache the per-substep constants of ``robot``."""
        self.robot = robot
        dt = self.params.physics_dt_s
        w, m = robot.winch, robot.mast
        self._winch = WinchBank(w.rate_max_m_s, w.accel_max_m_s2, w.lag_s, dt)
        limits = MastLimits.from_params(robot, self.params.actuators)
        self._mast = SetpointBank(limits.rate.tolist(), limits.accel.tolist(), dt)
        off = attachment_offsets(robot)
        self._cables = tuple(
            (th, h, float(off[i, 0]), float(off[i, 1]), float(off[i, 2]), 3 + 2 * i, 4 + 2 * i)
            for i, (th, h) in enumerate(
                zip(robot.mast_angles_rad, robot.mast_heights_m, strict=True)
            )
        )
        self._motor_forces = [m.torque_max_n_m] * 3 + [m.force_max_n] * 3

    def _geometry_key(self, robot: RobotParams) -> tuple:
        return (
            robot.base_radius_m,
            robot.mast_angles_rad,
            robot.mast_heights_m,
            robot.platform_radius_m,
            robot.platform_offset_m,
        )

    @property
    def client(self):
        """The underlying BulletClient (raises RuntimeError once closed)."""
        return self._world.client

    @property
    def time_s(self) -> float:
        return self._step_count * self.params.physics_dt_s

    @property
    def closed(self) -> bool:
        return self._world.closed

    @property
    def obstacles(self) -> tuple[Obstacle, ...]:
        return self._obstacles

    def set_obstacles(self, obstacles: tuple[Obstacle, ...] | list[Obstacle]) -> None:
        """Replace the scene's obstacles (drops saved snapshots: the body set changes)."""
        from ucpr_gym.sim.render import add_obstacle_body

        c = self.client
        for b in self._obstacle_bodies:
            c.removeBody(b)
        self._drop_snapshots()
        self._obstacles = tuple(obstacles)
        self._obstacle_bodies = [add_obstacle_body(c, o) for o in self._obstacles]

    # --- reset / commands --------------------------------------------------------------------

    def reset(
        self,
        p_m: object = DEFAULT_POSITION_M,
        mast_angle_rad: object = (0.0, 0.0, 0.0),
        mast_height_m: object = (0.0, 0.0, 0.0),
        robot: RobotParams | None = None,
    ) -> SimState:
        """Put the robot at rest in static equilibrium at ``p_m`` with the masts at the given
        offsets, for the *simulated* parameters (``robot`` replaces them, e.g. randomised).

        The winch rest lengths are ``L0 = L/(1 + T/EA)`` with T the static 3x3 solution, so
        nothing moves until the commands change. Time restarts at 0.

        Raises:
            ValueError: non-finite values, mast offsets beyond travel, or a pose the cables
                cannot hold (a static tension ≤ 0).
        """
        c = self.client
        new = self.robot if robot is None else robot
        p = check_vector3(p_m, "p_m")
        ang = self._check_mast(mast_angle_rad, "mast_angle_rad", new)
        hgt = self._check_mast(mast_height_m, "mast_height_m", new)
        q = make_q(np.array(p), np.array(ang), np.array(hgt))
        tension = solve_tensions(new, q, np.zeros(9))
        if not np.all(np.isfinite(tension)) or np.any(tension <= 0):
            raise ValueError(
                f"p_m={list(p)!r} with mast offsets {list(ang)!r} rad, "
                f"{list(hgt)!r} m cannot be held by the cables (static tensions "
                f"{np.round(tension, 3).tolist()!r} N must be > 0)"
            )
        if new != self.robot:
            if self._geometry_key(new) != self._geometry_key(self.robot):
                c.removeBody(self._body)
                self._drop_snapshots()
                self._body = build_robot(c, new)
                self._bind(c)
                if self._renderer is not None:
                    self._renderer.set_robot(new)
            else:
                set_masses(c, self._body, new)
            c.setGravity(0.0, 0.0, -new.gravity_m_s2)
            self._configure(new)
        for j, v in zip(EE_JOINTS, p, strict=True):
            c.resetJointState(self._body, j, v, 0.0)
        for j, v in zip(_MAST_ORDER, (*ang, *hgt), strict=True):
            c.resetJointState(self._body, j, v, 0.0)
        self._mast.reset((*ang, *hgt))
        self._send_mast_targets()
        length = self._lengths(p, ang, hgt)
        ea = self.robot.cable.stiffness_ea_n
        l0 = [L / (1.0 + t / ea) for L, t in zip(length, tension.tolist(), strict=True)]
        self._winch.reset(l0)
        self._cmd = list(l0)
        self._step_count = 0
        return self.state()

    def _lengths(self, p, ang, hgt) -> list[float]:
        R = self.robot.base_radius_m
        out = []
        for (th, h, ox, oy, oz, _, _), a, dh in zip(self._cables, ang, hgt, strict=True):
            dx = R * math.cos(th + a) - p[0] - ox
            dy = R * math.sin(th + a) - p[1] - oy
            dz = h + dh - p[2] - oz
            out.append(math.sqrt(dx * dx + dy * dy + dz * dz))
        return out

    def _check_mast(
        self, value: object, name: str, robot: RobotParams | None = None
    ) -> tuple[float, float, float]:
        v = check_vector3(value, name)
        mast = (robot or self.robot).mast
        lo, hi = mast.angle_travel_rad if name == "mast_angle_rad" else mast.height_travel_m
        for k, x in enumerate(v):
            if not lo - 1e-12 <= x <= hi + 1e-12:
                raise ValueError(f"{name}[{k}] = {x!r} is beyond the mast travel [{lo}, {hi}]")
        return v

    def _send_mast_targets(self) -> None:
        a = self.params.actuators
        sp = self._mast
        pybullet.setJointMotorControlArray(
            self._body,
            list(_MAST_ORDER),
            pybullet.POSITION_CONTROL,
            targetPositions=sp.pos,
            targetVelocities=sp.vel,
            forces=self._motor_forces,
            positionGains=[a.mast_position_gain] * 6,
            velocityGains=[a.mast_velocity_gain] * 6,
            physicsClientId=self._cid,
        )

    # --- stepping ----------------------------------------------------------------------------

    def step(
        self,
        length_cmd_m: object,
        mast_angle_rad: object | None = None,
        mast_height_m: object | None = None,
        n_substeps: int = 1,
        interpolate: bool = False,
    ) -> StepEvents:
        """Set the winch commands (and optionally new mast targets) and run physics substeps.

        Args:
            length_cmd_m: commanded cable rest lengths (3,), m, > 0.
            mast_angle_rad, mast_height_m: new mast targets (offsets, within travel); None
                keeps the current targets.
            n_substeps: physics steps to run.
            interpolate: ramp the winch commands linearly from the previous ones over the
                substeps (first-order hold) instead of holding them.

        Raises:
            ValueError: NaN/inf or non-positive lengths, mast targets beyond travel, bad
                ``n_substeps``. Nothing changes when it raises.
            RuntimeError: after ``close()``, or if the simulation diverged.
        """
        self.client  # noqa: B018 - raises if closed
        cmd = check_lengths(length_cmd_m)
        if (
            isinstance(n_substeps, bool)
            or not isinstance(n_substeps, (int, np.integer))
            or n_substeps < 1
        ):
            raise ValueError(f"n_substeps must be an int >= 1, got {n_substeps!r}")
        n = int(n_substeps)
        self._set_mast_targets(mast_angle_rad, mast_height_m)
        if interpolate:
            p = self._cmd
            cmds = [[p[i] + (k + 1) / n * (cmd[i] - p[i]) for i in range(3)] for k in range(n)]
        else:
            cmds = [cmd] * n
        self._cmd = cmd
        return self._run(cmds)

    def step_sequence(
        self,
        length_cmds_m: np.ndarray,
        mast_angle_rad: object | None = None,
        mast_height_m: object | None = None,
    ) -> StepEvents:
        """Run one physics substep per row of ``length_cmds_m`` (N, 3) (e.g. a feedforward
        sampled at the physics rate); mast targets as in :meth:`step`."""
        self.client  # noqa: B018 - raises if closed
        arr = np.asarray(length_cmds_m, dtype=float)
        if arr.ndim != 2 or arr.shape[1] != 3 or arr.shape[0] < 1:
            raise ValueError(f"length_cmds_m must have shape (N >= 1, 3), got {arr.shape}")
        if not np.all(np.isfinite(arr)) or np.any(arr <= 0):
            bad = arr[~(np.isfinite(arr) & (arr > 0))][0]
            raise ValueError(f"length commands must be finite and > 0, got {bad!r}")
        self._set_mast_targets(mast_angle_rad, mast_height_m)
        cmds = arr.tolist()
        self._cmd = cmds[-1]
        return self._run(cmds)

    def _set_mast_targets(
        self, mast_angle_rad: object | None, mast_height_m: object | None
    ) -> None:
        ang = None if mast_angle_rad is None else self._check_mast(mast_angle_rad, "mast_angle_rad")
        hgt = None if mast_height_m is None else self._check_mast(mast_height_m, "mast_height_m")
        if ang is not None or hgt is not None:
            tgt = self._mast.target
            self._mast.set_target((*(ang or tgt[:3]), *(hgt or tgt[3:])))

    def _run(self, cmds: list) -> StepEvents:
        lo, hi, ok = run_substeps(self, cmds)
        self._step_count += len(cmds)
        if not ok:
            raise RuntimeError(f"the simulation diverged at t = {self.time_s:.4f} s")
        lo_a, hi_a = np.array(lo), np.array(hi)
        return StepEvents(
            slack=lo_a <= 0.0,
            overload=hi_a > self.robot.cable.tension_max_n,
            tension_min_n=lo_a,
            tension_max_n=hi_a,
        )

    # --- reading -----------------------------------------------------------------------------

    def state(self) -> SimState:
        """The true state now, tensions from the cable law at this state (what the next
        substep applies) and the mast efforts PyBullet applied in the last substep.
        Every call returns fresh arrays."""
        self.client  # noqa: B018 - raises if closed
        js = self._get_states()
        (x, vx, _, _), (y, vy, _, _), (z, vz, _, _) = js[0], js[1], js[2]
        R = self.robot.base_radius_m
        ea, damp = self.robot.cable.stiffness_ea_n, self.robot.cable.damping_n_s_m
        l0 = self._winch.l0_m
        pulley, length, tension = [], [], []
        for i, (th, h, ox, oy, oz, ja, jh) in enumerate(self._cables):
            a, w = th + js[ja][0], js[ja][1]
            hz, hd = h + js[jh][0], js[jh][1]
            ax, ay = R * math.cos(a), R * math.sin(a)
            dx, dy, dz = ax - x - ox, ay - y - oy, hz - z - oz
            L = math.sqrt(dx * dx + dy * dy + dz * dz)
            ld = (dx * (-ay * w - vx) + dy * (ax * w - vy) + dz * (hd - vz)) / L
            t = ea * (L - l0[i]) / l0[i] + damp * ld if L > l0[i] else 0.0
            pulley.append((ax, ay, hz))
            length.append(L)
            tension.append(t if t > 0.0 else 0.0)
        ang = [js[j][0] for j in MAST_ANGLE_JOINTS]
        hgt = [js[j][0] for j in MAST_HEIGHT_JOINTS]
        return SimState(
            time_s=self.time_s,
            p_m=np.array([x, y, z]),
            v_m_s=np.array([vx, vy, vz]),
            mast_angle_rad=np.array(ang),
            mast_height_m=np.array(hgt),
            mast_angle_rate_rad_s=np.array([js[j][1] for j in MAST_ANGLE_JOINTS]),
            mast_height_rate_m_s=np.array([js[j][1] for j in MAST_HEIGHT_JOINTS]),
            pulley_m=np.array(pulley),
            cable_length_m=np.array(length),
            rest_length_m=np.array(l0),
            winch_rate_m_s=np.array(self._winch.v_m_s),
            tension_n=np.array(tension),
            mast_torque_n_m=np.array([js[j][3] for j in MAST_ANGLE_JOINTS]),
            mast_force_n=np.array([js[j][3] for j in MAST_HEIGHT_JOINTS]),
        )

    def pulley_positions_bullet(self) -> np.ndarray:
        """Pulley positions as PyBullet's link frames give them (3, 3) (for validation)."""
        states = self.client.getLinkStates(
            self._body, list(MAST_HEIGHT_JOINTS), computeForwardKinematics=1
        )
        return np.array([s[4] for s in states])

    def read_sensors(
        self, rng: np.random.Generator | None = None, state: SimState | None = None
    ) -> SensorReading:
        """Noisy sensor readings of the current state (or of ``state``; noise from ``rng``)."""
        return read_sensors(self.state() if state is None else state, self.sensors, rng)

    def clearance(self, state: SimState | None = None) -> Clearance:
        """Analytic cable-obstacle distances of the cable segments B_i→A_i now (or at
        ``state``, e.g. the one just read, to save a second read)."""
        st = self.state() if state is None else state
        b = st.p_m + attachment_offsets(self.robot)
        dist = segment_distances(b, st.pulley_m, self._obstacles)
        mind = dist.min(axis=1) if dist.shape[1] else np.full(3, np.inf)
        return Clearance(distance_m=dist, min_distance_m=mind, colliding=mind <= 0.0)

    def ray_hits(self) -> np.ndarray:
        """Per cable, whether PyBullet's ray test along B_i→A_i hits an obstacle (3,) bool."""
        st = self.state()
        b = st.p_m + attachment_offsets(self.robot)
        if not self._obstacle_bodies:
            return np.zeros(3, dtype=bool)
        hits = self.client.rayTestBatch(b.tolist(), st.pulley_m.tolist())
        return np.array([h[0] in self._obstacle_bodies for h in hits])

    # --- snapshots, rendering, closing -------------------------------------------------------

    def save_state(self) -> SimSnapshot:
        """Snapshot physics and actuator state; :meth:`restore_state` reproduces it bitwise."""
        sid = self._world.save_state()
        self._snapshots.add(sid)
        py = (self._winch.get_state(), self._mast.get_state(), tuple(self._cmd), self._step_count)
        return SimSnapshot(owner=id(self), bullet_state=sid, python_state=py)

    def restore_state(self, snapshot: SimSnapshot) -> None:
        """Return to a snapshot of this instance."""
        self.client  # noqa: B018 - raises if closed
        if snapshot.owner != id(self) or snapshot.bullet_state not in self._snapshots:
            raise ValueError(
                "snapshot does not belong to this simulator (or was dropped by a scene change)"
            )
        self._world.restore_state(snapshot.bullet_state)
        winch, mast, cmd, count = snapshot.python_state
        self._winch.set_state(winch)
        self._mast.set_state(mast)
        self._cmd = list(cmd)
        self._step_count = count
        self._send_mast_targets()

    def _drop_snapshots(self) -> None:
        for sid in self._snapshots:
            self._world.remove_state(sid)
        self._snapshots.clear()

    def set_reference_path(self, points_m: np.ndarray | None) -> None:
        """Polyline (N, 3) drawn in renders (None removes it)."""
        if self._renderer is not None:
            self._renderer.set_path(points_m)

    def render(self) -> np.ndarray | None:
        """An (H, W, 3) uint8 image for "rgb_array"; updates the GUI for "human"."""
        if self._renderer is None:
            raise RuntimeError("render() needs render_mode='rgb_array' or 'human'")
        st = self.state()
        return self._renderer.render(st.p_m + attachment_offsets(self.robot), st.pulley_m)

    def close(self) -> None:
        """Release the physics server; idempotent."""
        self._world.close()

    def __enter__(self) -> UcprSim:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
