"""Rendering: TinyRenderer images (headless) or the PyBullet GUI.

Cables are thin bodies (debug lines are not rendered off-screen): each is a row of
``CABLE_SEGMENTS`` overlapping thin cylinders spread from B_i to A_i, moved only when a frame is
rendered. They exist only in instances created with a render mode, so other instances do not
pay for them in ``stepSimulation``. The reference path is a marker, not an object: for
``rgb_array`` it is drawn into the image after projection with the renderer's own matrices and
hidden where the renderer's depth buffer shows something in front of it; in the GUI it is a
set of debug lines.
"""

from __future__ import annotations

import math

import numpy as np

from ucpr_gym.params import RobotParams
from ucpr_gym.settings import RenderParams
from ucpr_gym.sim._pybullet import BulletClient, pybullet

__all__ = ["CABLE_SEGMENTS", "Renderer"]

CABLE_SEGMENTS = 8
_NEAR_M, _FAR_M = 0.01, 20.0
_CABLE_RGBA = (0.1, 0.1, 0.1, 1.0)
_PATH_RGB = np.array([30, 170, 60], dtype=np.uint8)


def _z_to(u: np.ndarray) -> tuple[float, float, float, float]:
    """Quaternion (x, y, z, w) turning +Z onto the unit vector u."""
    ax, ay = -u[1], u[0]
    s = math.hypot(ax, ay)
    if s < 1e-12:
        return (0.0, 0.0, 0.0, 1.0) if u[2] > 0 else (1.0, 0.0, 0.0, 0.0)
    ang = math.atan2(s, u[2])
    k = math.sin(ang / 2) / s
    return (ax * k, ay * k, 0.0, math.cos(ang / 2))


class Renderer:
    """Camera, cable bodies and reference-path overlay of one simulator."""

    def __init__(self, c: BulletClient, robot: RobotParams, params: RenderParams, mode: str):
        self._c, self.params, self.mode = c, params, mode
        p = params
        self._view = c.computeViewMatrixFromYawPitchRoll(
            p.target_m, p.distance_m, p.yaw_deg, p.pitch_deg, 0.0, 2
        )
        self._proj = c.computeProjectionMatrixFOV(
            p.fov_deg, p.width_px / p.height_px, _NEAR_M, _FAR_M
        )
        if mode == "human":
            c.resetDebugVisualizerCamera(p.distance_m, p.yaw_deg, p.pitch_deg, p.target_m)
        self._cable_bodies: list[list[int]] = []
        self._path: np.ndarray | None = None
        self._path_lines: list[int] = []
        self.set_robot(robot)

    def set_robot(self, robot: RobotParams) -> None:
        """(Re)create the cable bodies for this robot's size."""
        c = self._c
        for row in self._cable_bodies:
            for b in row:
                c.removeBody(b)
        reach = math.hypot(
            2 * robot.base_radius_m, max(robot.mast_heights_m) + robot.mast.height_travel_m[1] + 0.1
        )
        self._seg_len = 1.05 * reach / CABLE_SEGMENTS
        vis = c.createVisualShape(
            pybullet.GEOM_CYLINDER,
            radius=self.params.cable_radius_m,
            length=self._seg_len,
            rgbaColor=_CABLE_RGBA,
        )
        far = [(0.0, 0.0, -100.0 - k) for k in range(CABLE_SEGMENTS)]
        self._cable_bodies = [
            list(c.createMultiBody(0.0, -1, vis, batchPositions=far, useMaximalCoordinates=True))
            for _ in range(3)
        ]

    def set_path(self, points_m: np.ndarray | None) -> None:
        c = self._c
        for line in self._path_lines:
            c.removeUserDebugItem(line)
        self._path_lines = []
        if points_m is None:
            self._path = None
            return
        pts = np.asarray(points_m, dtype=float)
        if pts.ndim != 2 or pts.shape[1] != 3 or len(pts) < 2 or not np.all(np.isfinite(pts)):
            raise ValueError(
                f"reference path must be (N >= 2, 3) finite points, got shape {pts.shape}"
            )
        self._path = pts
        if self.mode == "human":
            step = max(1, len(pts) // 200)
            sub = pts[::step]
            self._path_lines = [
                c.addUserDebugLine(a.tolist(), b.tolist(), _PATH_RGB / 255, 2)
                for a, b in zip(sub[:-1], sub[1:], strict=True)
            ]

    def _place_cables(self, b_m: np.ndarray, a_m: np.ndarray) -> None:
        c, s, n = self._c, self._seg_len, CABLE_SEGMENTS
        for row, b, a in zip(self._cable_bodies, b_m, a_m, strict=True):
            d = a - b
            length = float(np.linalg.norm(d))
            u = d / length if length > 0 else np.array([0.0, 0.0, 1.0])
            orn = _z_to(u)
            if length >= s:
                offs = s / 2 + np.arange(n) * (length - s) / (n - 1)
            else:
                offs = np.full(n, length / 2)
            for body, o in zip(row, offs, strict=True):
                c.resetBasePositionAndOrientation(body, (b + o * u).tolist(), orn)

    def render(self, b_m: np.ndarray, a_m: np.ndarray) -> np.ndarray | None:
        """Draw the scene with cables B_i→A_i; an (H, W, 3) uint8 image for rgb_array."""
        self._place_cables(np.asarray(b_m), np.asarray(a_m))
        if self.mode == "human":
            return None
        p = self.params
        w, h, rgba, depth, _ = self._c.getCameraImage(
            p.width_px,
            p.height_px,
            self._view,
            self._proj,
            renderer=pybullet.ER_TINY_RENDERER,
            flags=pybullet.ER_NO_SEGMENTATION_MASK,
        )
        img = np.array(rgba, dtype=np.uint8).reshape(h, w, 4)[:, :, :3].copy()
        if self._path is not None:
            self._overlay(img, np.asarray(depth, dtype=float).reshape(h, w))
        return img

    def _overlay(self, img: np.ndarray, depth: np.ndarray) -> None:
        """Draw the path polyline where nothing nearer covers it."""
        h, w = depth.shape
        view = np.asarray(self._view).reshape(4, 4).T  # PyBullet matrices are column-major
        proj = np.asarray(self._proj).reshape(4, 4).T
        pts = self._path
        hom = np.c_[pts, np.ones(len(pts))] @ (proj @ view).T
        front = hom[:, 3] > 1e-9
        ndc = hom[:, :3] / np.where(front, hom[:, 3], 1.0)[:, None]
        px = np.c_[(ndc[:, 0] + 1) / 2 * w, (1 - ndc[:, 1]) / 2 * h, (ndc[:, 2] + 1) / 2]
        for a, b, ok in zip(px[:-1], px[1:], front[:-1] & front[1:], strict=True):
            if not ok:
                continue
            n = int(max(abs(b[0] - a[0]), abs(b[1] - a[1])) * 2) + 2
            t = np.linspace(0.0, 1.0, n)[:, None]
            s = a + t * (b - a)
            u, v = np.floor(s[:, 0]).astype(int), np.floor(s[:, 1]).astype(int)
            inside = (u >= 0) & (u < w) & (v >= 0) & (v < h)
            u, v, z = u[inside], v[inside], s[inside, 2]
            visible = z <= depth[v, u] + 2e-4
            img[v[visible], u[visible]] = _PATH_RGB
