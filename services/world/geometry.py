"""The geometry every layer shares, vectorized over points (metres, radians).

Signed distances to the scenario's shapes (negative inside, zero on the boundary, positive
outside): they validate scenarios, give the sim's clearance and the report's, and let tests check
that a scenario is solvable on a grid. Distances and lengths along polylines (a plan, a driven
path), and angle wrapping: the planner, the controller and the bench use the same ones.
"""
from __future__ import annotations

import math

import numpy as np

from wolfnav.world.model import Obstacle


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


def segment_point_distance(a: np.ndarray, d: np.ndarray, c) -> np.ndarray:
    """Distance from point c (2,) to each segment a + t·d, t in [0, 1]; a, d (E, 2)."""
    q = np.asarray(c, dtype=float)
    den = np.maximum((d * d).sum(axis=1), 1e-18)  # a zero-length segment is its point
    t = np.clip(((q - a) * d).sum(axis=1) / den, 0.0, 1.0)
    return np.hypot(*(a + t[:, None] * d - q).T)


def distance_to_polyline(p, points: np.ndarray) -> float:
    """Least distance (m) from point p to the polyline through `points` (n, 2)."""
    P = np.asarray(points, dtype=float).reshape(-1, 2)
    if len(P) == 1:
        return float(np.hypot(*(np.asarray(p, dtype=float) - P[0])))
    return float(np.min(segment_point_distance(P[:-1], np.diff(P, axis=0), p)))


def polyline_length(P: np.ndarray) -> float:
    """Length (m) of the polyline through the (n, 2) points; 0 for one point, NaN for none."""
    P = np.asarray(P, dtype=float)
    if len(P) < 2:
        return 0.0 if len(P) else math.nan
    return float(np.sum(np.hypot(*np.diff(P, axis=0).T)))


def wrap_angle(a):
    """Angles (rad) folded into [-π, π]."""
    return np.arctan2(np.sin(a), np.cos(a))
