"""Obstacle bodies in the PyBullet world (static, with collision shapes for ray tests)."""

from __future__ import annotations

import numpy as np

from ucpr_gym.geometry import Box, Cylinder, Obstacle, Sphere, segment_distances
from ucpr_gym.sim._pybullet import BulletClient, pybullet
from ucpr_gym.sim.state import Clearance

__all__ = ["ObstacleBodies", "add_obstacle_body"]

_OBSTACLE_RGBA = (0.8, 0.2, 0.2, 1.0)


def add_obstacle_body(c: BulletClient, obstacle: Obstacle) -> int:
    """A static body (collision + visual shape) for ``obstacle``; returns its id."""
    orn = (0.0, 0.0, 0.0, 1.0)
    if isinstance(obstacle, Sphere):
        col = c.createCollisionShape(pybullet.GEOM_SPHERE, radius=obstacle.radius_m)
        vis = c.createVisualShape(
            pybullet.GEOM_SPHERE, radius=obstacle.radius_m, rgbaColor=_OBSTACLE_RGBA
        )
    elif isinstance(obstacle, Box):
        col = c.createCollisionShape(pybullet.GEOM_BOX, halfExtents=obstacle.half_extents_m)
        vis = c.createVisualShape(
            pybullet.GEOM_BOX, halfExtents=obstacle.half_extents_m, rgbaColor=_OBSTACLE_RGBA
        )
        orn = c.getQuaternionFromEuler((0.0, 0.0, obstacle.yaw_rad))
    elif isinstance(obstacle, Cylinder):
        col = c.createCollisionShape(
            pybullet.GEOM_CYLINDER, radius=obstacle.radius_m, height=obstacle.height_m
        )
        vis = c.createVisualShape(
            pybullet.GEOM_CYLINDER,
            radius=obstacle.radius_m,
            length=obstacle.height_m,
            rgbaColor=_OBSTACLE_RGBA,
        )
    else:
        raise TypeError(f"not an obstacle: {obstacle!r}")
    return c.createMultiBody(0.0, col, vis, obstacle.center_m, orn)


class ObstacleBodies:
    """The obstacles of one scene and their PyBullet bodies in the client ``c``."""

    def __init__(self, c: BulletClient):
        self._client = c
        self.obstacles: tuple[Obstacle, ...] = ()
        self.body_ids: list[int] = []

    def replace(self, obstacles: tuple[Obstacle, ...] | list[Obstacle]) -> None:
        """Remove the current bodies and add one per obstacle of ``obstacles``."""
        c = self._client
        for b in self.body_ids:
            c.removeBody(b)
        self.obstacles = tuple(obstacles)
        self.body_ids = [add_obstacle_body(c, o) for o in self.obstacles]

    def clearance(self, b_m: np.ndarray, a_m: np.ndarray) -> Clearance:
        """Analytic distances of the segments b→a (3, 3) to the obstacles."""
        dist = segment_distances(b_m, a_m, self.obstacles)
        mind = dist.min(axis=1) if dist.shape[1] else np.full(3, np.inf)
        return Clearance(distance_m=dist, min_distance_m=mind, colliding=mind <= 0.0)

    def ray_hits(self, b_m: np.ndarray, a_m: np.ndarray) -> np.ndarray:
        """Per segment b→a (3, 3), whether PyBullet's ray test hits an obstacle (3,) bool."""
        if not self.body_ids:
            return np.zeros(len(b_m), dtype=bool)
        hits = self._client.rayTestBatch(np.asarray(b_m).tolist(), np.asarray(a_m).tolist())
        return np.array([h[0] in self.body_ids for h in hits])
