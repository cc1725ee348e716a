"""Signed distances to the scenario's shapes, vectorized over points.

Used to validate scenarios (start and goal clear of obstacles) and by tests that check a
scenario is solvable on a grid; the map server can rasterize with the same functions.
Negative inside, zero on the boundary, positive outside (metres).
"""
from __future__ import annotations

import numpy as np

from wolfnav.sim2d.model import Obstacle


def circle_sdf(points: np.ndarray, center, radius_m: float) -> np.ndarray:
    """Signed distance from (..., 2) points to a disc."""
    p = np.asarray(points, dtype=float)
    return np.hypot(p[..., 0] - center[0], p[..., 1] - center[1]) - radius_m


def box_sdf(points: np.ndarray, center, size, angle_rad: float) -> np.ndarray:
    """Signed distance from (..., 2) points to a box of `size` (width, height) rotated by `angle_rad`."""
    p = np.asarray(points, dtype=float)
    dx, dy = p[..., 0] - center[0], p[..., 1] - center[1]
    c, s = np.cos(angle_rad), np.sin(angle_rad)
    # Into the box frame (rotate by -angle), then the usual box distance.
    qx = np.abs(c * dx + s * dy) - 0.5 * size[0]
    qy = np.abs(-s * dx + c * dy) - 0.5 * size[1]
    outside = np.hypot(np.maximum(qx, 0.0), np.maximum(qy, 0.0))
    inside = np.minimum(np.maximum(qx, qy), 0.0)
    return outside + inside


def obstacle_sdf(obstacle: Obstacle, points: np.ndarray, center=None) -> np.ndarray:
    """Signed distance to `obstacle`, placed at `center` (default: its scenario center)."""
    c = obstacle.center if center is None else center
    if obstacle.kind == "circle":
        return circle_sdf(points, c, obstacle.radius_m)
    return box_sdf(points, c, obstacle.size, obstacle.angle_rad)


def bounds_clearance(points: np.ndarray, bounds) -> np.ndarray:
    """Distance from (..., 2) points to the nearest bound wall; negative outside the bounds."""
    p = np.asarray(points, dtype=float)
    xmin, ymin, xmax, ymax = bounds
    return np.minimum.reduce([p[..., 0] - xmin, xmax - p[..., 0], p[..., 1] - ymin, ymax - p[..., 1]])
