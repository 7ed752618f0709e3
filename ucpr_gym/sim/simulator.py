"""The simulated UCPR (:class:`UcprSim`): masts, elastic unilateral cables, winches, sensors.

Typical use (e.g. a Gymnasium env at 50 Hz over a 1 kHz physics step)::

    sim = UcprSim(robot)                       # any RobotParams (randomised ones too)
    sim.reset(p_m=(0, 0, 0.3))                 # static equilibrium for *these* parameters
    n = sim.params.substeps(0.02)
    events = sim.step(length_cmd_m, mast_angle_rad, mast_height_m, n_substeps=n)
    state = sim.state()                        # true state, tensions, mast efforts
    reading = sim.read_sensors(rng)            # noisy, from the caller's Generator
    clear = sim.clearance()                    # cable-obstacle distances and hits

The physics substep (cable law, forces, winches, mast set-points) is
:func:`ucpr_gym.sim.kernel.run_substeps`, run on the :class:`~ucpr_gym.sim.cables.Cables`
state; the masts are held by PyBullet position motors (force-limited, set-points rate- and
acceleration-limited) and their reported efforts are PyBullet's applied motor efforts.
"""

from __future__ import annotations

import numpy as np

from ucpr_gym.geometry import Obstacle
from ucpr_gym.model.kinematics import attachment_offsets
from ucpr_gym.params import RobotParams, default_robot
from ucpr_gym.settings import RenderParams, SensorParams, SimParams
from ucpr_gym.sim.bullet import BulletWorld
from ucpr_gym.sim.cables import Cables
from ucpr_gym.sim.joints import EE_JOINTS, MAST_JOINTS
from ucpr_gym.sim.kernel import run_substeps
from ucpr_gym.sim.multibody import RobotBody, build_robot, geometry_key, set_masses
from ucpr_gym.sim.obstacles import ObstacleBodies
from ucpr_gym.sim.render import Renderer
from ucpr_gym.sim.sensors import SensorReading, read_sensors
from ucpr_gym.sim.state import (
    Clearance,
    ControlState,
    SimSnapshot,
    SimState,
    StepEvents,
    check_command_rows,
    check_lengths,
    check_mast_offsets,
    check_substeps,
    check_vector3,
)

__all__ = ["DEFAULT_POSITION_M", "UcprSim"]

DEFAULT_POSITION_M = (0.0, 0.0, 0.3)
RENDER_MODES = ("human", "rgb_array")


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
        self.params = SimParams() if params is None else params
        self.sensors = SensorParams() if sensors is None else sensors
        self.render_mode = render_mode
        robot = default_robot() if robot is None else robot
        self._world = BulletWorld(
            self.params.physics_dt_s,
            robot.gravity_m_s2,
            gui=render_mode == "human",
            solver_iterations=self.params.solver_iterations,
        )
        c = self._world.client
        self._build(robot)
        self._cables = Cables(robot, self.params)
        self._scene = ObstacleBodies(c)
        self._renderer = None
        self._step_count = 0
        self.set_obstacles(obstacles)
        if render_mode is not None:
            self._renderer = Renderer(c, robot, render or RenderParams(), render_mode)
        self.reset()

    def _build(self, robot: RobotParams) -> None:
        c = self._world.client
        self._body = build_robot(c, robot)
        self._cid = self._world.client_id
        self._robot_body = RobotBody(self._cid, self._body)

    @property
    def robot(self) -> RobotParams:
        """The simulated parameters (replaced by ``reset(robot=...)``)."""
        return self._cables.robot

    @property
    def client(self):
        """The underlying BulletClient (raises RuntimeError once closed)."""
        return self._world.client

    @property
    def body_id(self) -> int:
        """PyBullet id of the robot's multibody (joints: see :mod:`ucpr_gym.sim.multibody`)."""
        return self._body

    @property
    def time_s(self) -> float:
        return self._step_count * self.params.physics_dt_s

    @property
    def closed(self) -> bool:
        return self._world.closed

    @property
    def obstacles(self) -> tuple[Obstacle, ...]:
        return self._scene.obstacles

    def set_obstacles(self, obstacles: tuple[Obstacle, ...] | list[Obstacle]) -> None:
        """Replace the scene's obstacles (drops saved snapshots: the body set changes)."""
        self.client  # noqa: B018 - raises if closed
        self._world.remove_states()
        self._scene.replace(obstacles)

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
        old = self.robot
        new = old if robot is None else robot
        p = check_vector3(p_m, "p_m")
        ang = check_mast_offsets(mast_angle_rad, "mast_angle_rad", new.mast)
        hgt = check_mast_offsets(mast_height_m, "mast_height_m", new.mast)
        cables = self._cables if new == old else Cables(new, self.params)
        l0 = cables.static_rest_lengths(p, ang, hgt)  # raises before anything changes
        if new != old:
            if geometry_key(new) != geometry_key(old):
                c.removeBody(self._body)
                self._world.remove_states()
                self._build(new)
                if self._renderer is not None:
                    self._renderer.set_robot(new)
            else:
                set_masses(c, self._body, new)
            c.setGravity(0.0, 0.0, -new.gravity_m_s2)
            self._cables = cables
        for j, v in zip((*EE_JOINTS, *MAST_JOINTS), (*p, *ang, *hgt), strict=True):
            c.resetJointState(self._body, j, v, 0.0)
        cables.reset(l0, (*ang, *hgt))
        self._robot_body.send_mast_targets(self._cables)
        self._step_count = 0
        return self.state()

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
        n = check_substeps(n_substeps)
        self._cables.set_mast_targets(mast_angle_rad, mast_height_m)
        return self._run(self._cables.hold_commands(cmd, n, interpolate))

    def step_sequence(
        self,
        length_cmds_m: np.ndarray,
        mast_angle_rad: object | None = None,
        mast_height_m: object | None = None,
    ) -> StepEvents:
        """Run one physics substep per row of ``length_cmds_m`` (N, 3) (e.g. a feedforward
        sampled at the physics rate); mast targets as in :meth:`step`."""
        self.client  # noqa: B018 - raises if closed
        cmds = check_command_rows(length_cmds_m)
        self._cables.set_mast_targets(mast_angle_rad, mast_height_m)
        self._cables.command_m = cmds[-1]
        return self._run(cmds)

    def _run(self, cmds: list) -> StepEvents:
        lo, hi, ok = run_substeps(self._robot_body, self._cables, cmds)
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
        return self._cables.read_state(self._robot_body.read_joints(), self.time_s)

    def control_state(self) -> ControlState:
        """What :meth:`state` gives of the end-effector position, pulleys, tensions and mast
        offsets (and the time), without the rest (a cheaper read for a control loop)."""
        self.client  # noqa: B018 - raises if closed
        return self._cables.read_control_state(self._robot_body.read_joints(), self.time_s)

    def pulley_positions_bullet(self) -> np.ndarray:
        """Pulley positions as PyBullet's link frames give them (3, 3) (for validation)."""
        self.client  # noqa: B018 - raises if closed
        return self._robot_body.pulley_positions()

    def read_sensors(
        self, rng: np.random.Generator | None = None, state: SimState | None = None
    ) -> SensorReading:
        """Noisy sensor readings of the current state (or of ``state``; noise from ``rng``)."""
        return read_sensors(self.state() if state is None else state, self.sensors, rng)

    def clearance(self, state: SimState | None = None) -> Clearance:
        """Analytic cable-obstacle distances of the cable segments B_i→A_i now (or at
        ``state``, e.g. the one just read, to save a second read)."""
        st = self.state() if state is None else state
        return self._scene.clearance(st.p_m + attachment_offsets(self.robot), st.pulley_m)

    def ray_hits(self) -> np.ndarray:
        """Per cable, whether PyBullet's ray test along B_i→A_i hits an obstacle (3,) bool."""
        st = self.state()
        return self._scene.ray_hits(st.p_m + attachment_offsets(self.robot), st.pulley_m)

    # --- snapshots, rendering, closing -------------------------------------------------------

    def save_state(self) -> SimSnapshot:
        """Snapshot physics and actuator state; :meth:`restore_state` reproduces it bitwise."""
        sid = self._world.save_state()
        py = (self._cables.get_state(), self._step_count)
        return SimSnapshot(owner=id(self), bullet_state=sid, python_state=py)

    def restore_state(self, snapshot: SimSnapshot) -> None:
        """Return to a snapshot of this instance."""
        self.client  # noqa: B018 - raises if closed
        if snapshot.owner != id(self) or not self._world.has_state(snapshot.bullet_state):
            raise ValueError(
                "snapshot does not belong to this simulator (or was dropped by a scene change)"
            )
        self._world.restore_state(snapshot.bullet_state)
        cables, self._step_count = snapshot.python_state
        self._cables.set_state(cables)
        self._robot_body.send_mast_targets(self._cables)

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
