"""A thin wrapper over one ``BulletClient``: its own physics server, never the global one.

DIRECT by default; GUI only for ``render_mode="human"`` (one GUI per process is a PyBullet
limit). After :meth:`BulletWorld.close` every use raises ``RuntimeError`` saying so, instead of
PyBullet's "Not connected to physics server".
"""

from __future__ import annotations

import os
import sys

from ucpr_gym.sim._pybullet import BulletClient, pybullet, quiet_fds

__all__ = ["BulletWorld"]


class BulletWorld:
    """One physics server with gravity, a fixed time step and in-memory state snapshots.

    Args:
        dt_s: physics time step.
        gravity_m_s2: magnitude of gravity along −Z.
        gui: open the PyBullet GUI instead of a DIRECT (headless) server.
        solver_iterations: constraint-solver iterations per step.
    """

    def __init__(
        self, dt_s: float, gravity_m_s2: float, gui: bool = False, solver_iterations: int = 10
    ):
        mode = pybullet.GUI if gui else pybullet.DIRECT
        if gui and sys.platform.startswith("linux") and not os.environ.get("DISPLAY"):
            # PyBullet's GUI would end the whole process ("cannot connect to X server").
            raise RuntimeError(
                "render_mode='human' opens the PyBullet GUI, which needs a "
                "display (DISPLAY is not set); use render_mode='rgb_array' "
                "on a headless machine"
            )
        if gui:
            self._client: BulletClient | None = BulletClient(connection_mode=mode)
        else:
            with quiet_fds():  # "argv[0]=" on every DIRECT connect
                self._client = BulletClient(connection_mode=mode)
        self.gui = gui
        self.dt_s = float(dt_s)
        c = self._client
        c.resetSimulation()
        c.setTimeStep(self.dt_s)
        c.setGravity(0.0, 0.0, -float(gravity_m_s2))
        # Deterministic solver settings; no split impulse or ERP needed without contacts.
        c.setPhysicsEngineParameter(
            numSolverIterations=int(solver_iterations), deterministicOverlappingPairs=1
        )
        if gui:
            c.configureDebugVisualizer(c.COV_ENABLE_GUI, 0)
        self._states: set[int] = set()

    @property
    def client(self) -> BulletClient:
        """The BulletClient; raises RuntimeError once closed."""
        if self._client is None:
            raise RuntimeError("the simulator is closed; create a new one")
        return self._client

    @property
    def client_id(self) -> int:
        """The physics client id (``physicsClientId`` of the module-level pybullet calls)."""
        return self.client._client

    @property
    def closed(self) -> bool:
        return self._client is None

    def save_state(self) -> int:
        """Snapshot of all bodies in memory; returns its id."""
        sid = self.client.saveState()
        self._states.add(sid)
        return sid

    def restore_state(self, state_id: int) -> None:
        """Restore a snapshot taken by :meth:`save_state` of this world."""
        if state_id not in self._states:
            raise ValueError(f"unknown state id {state_id!r} (not saved by this simulator)")
        self.client.restoreState(stateId=state_id)

    def has_state(self, state_id: int) -> bool:
        """Whether ``state_id`` is a live snapshot of this world."""
        return state_id in self._states

    def remove_states(self) -> None:
        """Free every snapshot (e.g. when the set of bodies changes)."""
        for sid in self._states:
            self.client.removeState(sid)
        self._states.clear()

    def close(self) -> None:
        """Disconnect; idempotent."""
        if self._client is not None:
            try:
                self._client.disconnect()
            except pybullet.error:
                pass
            self._client = None
            self._states.clear()

    def __del__(self) -> None:
        try:
            self.close()
        except Exception:  # noqa: BLE001 - interpreter shutdown
            pass
