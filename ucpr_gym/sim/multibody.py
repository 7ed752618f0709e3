"""The UCPR multibody in a PyBullet world (one body, nine joints, no collision shapes).

:func:`build_robot` creates it, :class:`RobotBody` binds the per-substep joint calls to it.

Joints (in this order, indices 0-8): end-effector prismatic X, Y, Z (world axes from the
origin, so the joint positions *are* P = [x, y, z] and the end-effector can only translate);
then per mast i a revolute joint about the base's Z axis (Δθ_i) followed by a prismatic joint
along Z (ΔH_i). The pulley carriage (the prismatic link) carries the whole mast mass m_c at
radius R with zero own inertia, and the revolute link is massless on the axis, so the rail
drive sees I_θ = m_c R² exactly (paper eq. 11) and the cylinder lifts m_c. The X and Y links of
the end-effector carry 1e-9 kg (Bullet wants non-zero masses), the Z link m_e.

No link has a collision shape, so the robot never makes contacts (nothing to filter, nothing to
cost). Visual shapes are cheap and always present for rendering.
"""

from __future__ import annotations

import math

import numpy as np

from ucpr_gym.params import RobotParams
from ucpr_gym.sim._pybullet import BulletClient, pybullet
from ucpr_gym.sim.cables import Cables
from ucpr_gym.sim.joints import EE_JOINTS, MAST_HEIGHT_JOINTS, MAST_JOINTS, NJ

__all__ = [
    "RobotBody",
    "build_robot",
    "geometry_key",
    "set_masses",
]

_TINY_KG = 1e-9
_IDENT = (0.0, 0.0, 0.0, 1.0)
_GREY, _BLUE, _STEEL, _ORANGE = (
    (0.6, 0.6, 0.6, 1),
    (0.15, 0.25, 0.55, 1),
    (0.75, 0.75, 0.8, 1),
    (0.95, 0.5, 0.1, 1),
)


def _visuals(c: BulletClient, robot: RobotParams) -> tuple[int, list[int]]:
    """Visual shapes: base disc, mast poles, carriages with pulleys, end-effector."""
    R = robot.base_radius_m
    lo, hi = robot.mast.height_travel_m
    base = c.createVisualShape(
        pybullet.GEOM_CYLINDER,
        radius=R + 0.06,
        length=0.02,
        visualFramePosition=(0, 0, -0.01),
        rgbaColor=_GREY,
    )
    links: list[int] = [-1, -1]
    ee_h = max(2 * abs(robot.platform_offset_m), 0.02)
    links.append(
        c.createVisualShape(
            pybullet.GEOM_CYLINDER,
            radius=max(robot.platform_radius_m, 0.02),
            length=ee_h,
            visualFramePosition=(0, 0, robot.platform_offset_m - ee_h / 2),
            rgbaColor=_ORANGE,
        )
    )
    for th, h in zip(robot.mast_angles_rad, robot.mast_heights_m, strict=True):
        pole = max(h + lo - 0.03, 0.01)
        links.append(
            c.createVisualShape(
                pybullet.GEOM_CYLINDER,
                radius=0.02,
                length=pole,
                rgbaColor=_BLUE,
                visualFramePosition=(R * math.cos(th), R * math.sin(th), pole / 2),
            )
        )
        rod = hi - lo + 0.04
        links.append(
            c.createVisualShapeArray(
                shapeTypes=[pybullet.GEOM_CYLINDER, pybullet.GEOM_SPHERE],
                radii=[0.01, 0.025],
                lengths=[rod, 0.0],
                visualFramePositions=[(0, 0, -rod / 2), (0, 0, 0)],
                rgbaColors=[_STEEL, _GREY],
            )
        )
    return base, links


def build_robot(c: BulletClient, robot: RobotParams) -> int:
    """Create the robot multibody at its nominal state; returns the body id."""
    R = robot.base_radius_m
    base_vis, link_vis = _visuals(c, robot)
    masses = [_TINY_KG, _TINY_KG, robot.end_effector_mass_kg]
    positions = [(0.0, 0.0, 0.0)] * 3
    parents = [0, 1, 2]
    types = [pybullet.JOINT_PRISMATIC] * 3
    axes = [(1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)]
    for th, h in zip(robot.mast_angles_rad, robot.mast_heights_m, strict=True):
        n = len(masses)
        masses += [_TINY_KG, robot.mast_mass_kg]
        positions += [(0.0, 0.0, 0.0), (R * math.cos(th), R * math.sin(th), h)]
        parents += [0, n + 1]
        types += [pybullet.JOINT_REVOLUTE, pybullet.JOINT_PRISMATIC]
        axes += [(0.0, 0.0, 1.0), (0.0, 0.0, 1.0)]
    body = c.createMultiBody(
        baseMass=0.0,
        baseCollisionShapeIndex=-1,
        baseVisualShapeIndex=base_vis,
        basePosition=(0.0, 0.0, 0.0),
        baseOrientation=_IDENT,
        linkMasses=masses,
        linkCollisionShapeIndices=[-1] * NJ,
        linkVisualShapeIndices=link_vis,
        linkPositions=positions,
        linkOrientations=[_IDENT] * NJ,
        linkInertialFramePositions=[(0.0, 0.0, 0.0)] * NJ,
        linkInertialFrameOrientations=[_IDENT] * NJ,
        linkParentIndices=parents,
        linkJointTypes=types,
        linkJointAxis=axes,
    )
    for j in range(NJ):
        # No Bullet damping or friction: the cable law is the only dissipation.
        c.changeDynamics(
            body,
            j,
            linearDamping=0.0,
            angularDamping=0.0,
            jointDamping=0.0,
            lateralFriction=0.0,
            localInertiaDiagonal=(0.0, 0.0, 0.0),
            maxJointVelocity=1e3,
        )
    c.changeDynamics(body, -1, linearDamping=0.0, angularDamping=0.0)
    # The end-effector joints are free: switch off PyBullet's default velocity motors.
    c.setJointMotorControlArray(
        body, list(EE_JOINTS), pybullet.VELOCITY_CONTROL, forces=[0.0, 0.0, 0.0]
    )
    return body


def geometry_key(robot: RobotParams) -> tuple:
    """What the multibody's shape is built from (a change needs a new body; masses can be
    changed in place with :func:`set_masses`)."""
    return (
        robot.base_radius_m,
        robot.mast_angles_rad,
        robot.mast_heights_m,
        robot.platform_radius_m,
        robot.platform_offset_m,
    )


def set_masses(c: BulletClient, body: int, robot: RobotParams) -> None:
    """Apply m_e and m_c of ``robot`` to an existing body (per-episode randomisation)."""
    c.changeDynamics(body, EE_JOINTS[2], mass=robot.end_effector_mass_kg)
    for j in MAST_HEIGHT_JOINTS:
        c.changeDynamics(body, j, mass=robot.mast_mass_kg)


class RobotBody:
    """The robot body ``body_id`` in the physics server ``client_id`` and its joint calls.

    Attributes:
        read_joints: ``() -> getJointStates`` of the nine joints, in joint order.
        set_motors: ``pybullet.setJointMotorControlArray``.
        step: ``pybullet.stepSimulation``.
    """

    __slots__ = ("body_id", "client_id", "read_joints", "set_motors", "step")

    def __init__(self, client_id: int, body_id: int):
        self.client_id, self.body_id = client_id, body_id
        joints = list(range(NJ))
        get = pybullet.getJointStates
        self.read_joints = lambda: get(body_id, joints, physicsClientId=client_id)
        self.set_motors = pybullet.setJointMotorControlArray
        self.step = pybullet.stepSimulation

    def send_mast_targets(self, cables: Cables) -> None:
        """Position-control the six mast joints towards the set-points of ``cables.mast``
        with its motor limits and gains."""
        sp = cables.mast
        pybullet.setJointMotorControlArray(
            self.body_id,
            list(MAST_JOINTS),
            pybullet.POSITION_CONTROL,
            targetPositions=sp.pos,
            targetVelocities=sp.vel,
            forces=cables.motor_forces,
            positionGains=cables.position_gains,
            velocityGains=cables.velocity_gains,
            physicsClientId=self.client_id,
        )

    def pulley_positions(self) -> np.ndarray:
        """Pulley positions as PyBullet's link frames give them (3, 3)."""
        states = pybullet.getLinkStates(
            self.body_id,
            list(MAST_HEIGHT_JOINTS),
            computeForwardKinematics=1,
            physicsClientId=self.client_id,
        )
        return np.array([s[4] for s in states])
